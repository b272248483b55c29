"""Export ground truth in the evaluator's JSON Lines format (``catpose.evaluation.formats``).

One line per frame: ``sequence_id``, ``frame_id``, ``category``, ``intrinsics`` (portrait OpenCV
pixels), ``image_size`` [w, h], ``plane`` (Objectron camera frame) or null, and ``objects`` with
``category``, ``keypoints_2d`` (9x2 px), ``keypoints_3d`` (9x3, Objectron camera frame, m),
``scale``, ``visibility``, ``symmetric``.
"""

from __future__ import annotations

import os
from collections.abc import Iterable

from catpose.data.errors import ReadStats
from catpose.data.read import read_samples
from catpose.evaluation.formats import frame_record_from_sample, write_jsonl

__all__ = ["export_gt_jsonl"]


def export_gt_jsonl(
    path_in: str | os.PathLike | Iterable[str | os.PathLike],
    out_jsonl: str | os.PathLike,
    *,
    skip_bad: bool = False,
    stats: ReadStats | None = None,
) -> int:
    """Write the ground truth of every frame under ``path_in`` (any form) to ``out_jsonl``.

    Streams: frames are converted one at a time. Returns the number of frames written.
    """
    samples = read_samples(path_in, skip_bad=skip_bad, stats=stats)
    return write_jsonl(out_jsonl, (frame_record_from_sample(s) for s in samples))

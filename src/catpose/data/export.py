"""Export ground truth in the evaluator's JSON Lines format (``catpose.evaluation.formats``).

One line per frame: ``sequence_id``, ``frame_id``, ``category``, ``intrinsics`` (portrait OpenCV
pixels), ``image_size`` [w, h], ``plane`` (Objectron camera frame) or null, and ``objects`` with
``category``, ``keypoints_2d`` (9x2 px), ``keypoints_3d`` (9x3, Objectron camera frame, m),
``scale``, ``visibility``, ``symmetric``.

The file is written atomically: lines go to a temporary file next to ``out_jsonl`` that replaces
it only once every frame was read, so a read error (a truncated shard) leaves no partial file.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable

from catpose.data.errors import ReadStats
from catpose.data.read import read_samples
from catpose.evaluation.formats import frame_record_from_sample
from catpose.io import atomic_open, check_output_file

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

    Raises:
        ValueError: ``out_jsonl`` is an existing folder; or (from the readers) unreadable data,
            in which case ``out_jsonl`` is left as it was.
    """
    out = check_output_file(out_jsonl, "output")
    samples = read_samples(path_in, skip_bad=skip_bad, stats=stats)
    n = 0
    with atomic_open(out) as f:
        for sample in samples:
            rec = frame_record_from_sample(sample)
            f.write(json.dumps(rec.to_json(), separators=(",", ":")) + "\n")
            n += 1
    return n

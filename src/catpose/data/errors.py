"""Errors and skip accounting shared by every reader in :mod:`catpose.data`."""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

log = logging.getLogger(__name__)


class DataFormatError(ValueError):
    """A file does not hold what its form promises.

    The message names the file, the record (or frame) and what was wrong, e.g.
    ``"cup_train-00000-of-00001: record 17 at byte 123456: data CRC mismatch (expected
    0x1234abcd, got 0x0badf00d)"``.
    """


@dataclass
class ReadStats:
    """Counts what a reader produced and what it skipped (``skip_bad=True``).

    Attributes:
        frames: frames yielded.
        skipped: bad records/frames/files skipped (a bad SequenceExample record counts once; a
            corrupt stretch of a TFRecord file jumped over by resynchronisation counts once).
        dropped_bytes: bytes of TFRecord files jumped over while resynchronising after a
            corrupt header (each stretch is also named, with its offsets, in ``errors``).
        errors: the messages of the skipped items, in order (capped at ``max_errors``).
        intrinsics_checked: annotated frames whose intrinsics were checked against their
            keypoints (``point_3d`` reprojected onto ``point_2d``).
        intrinsics_fallback: frames where the preferred intrinsics (from ``camera/projection``)
            did not reproject but another convention did (that one was used).
        intrinsics_mismatch: frames where no convention reprojects within the tolerance.
        intrinsics_messages: what was found on those frames (capped at ``max_errors``).
    """

    frames: int = 0
    skipped: int = 0
    dropped_bytes: int = 0
    errors: list[str] = field(default_factory=list)
    intrinsics_checked: int = 0
    intrinsics_fallback: int = 0
    intrinsics_mismatch: int = 0
    intrinsics_messages: list[str] = field(default_factory=list)
    max_errors: int = 1000

    def skip(self, err: Exception, dropped_bytes: int = 0) -> None:
        self.skipped += 1
        self.dropped_bytes += int(dropped_bytes)
        if len(self.errors) < self.max_errors:
            self.errors.append(str(err))
        log.warning("skipping bad input: %s", err)

    def intrinsics(self, outcome: str, message: str = "") -> None:
        """Count one intrinsics check: ``"ok"``, ``"fallback"`` or ``"mismatch"``."""
        self.intrinsics_checked += 1
        if outcome == "ok":
            return
        if outcome == "fallback":
            self.intrinsics_fallback += 1
        else:
            self.intrinsics_mismatch += 1
        if len(self.intrinsics_messages) < self.max_errors:
            self.intrinsics_messages.append(message)
        log.warning("intrinsics: %s", message)

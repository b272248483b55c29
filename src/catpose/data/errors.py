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
        skipped: bad records/frames skipped (a bad SequenceExample record counts once).
        errors: the messages of the skipped items, in order (capped at ``max_errors``).
    """

    frames: int = 0
    skipped: int = 0
    errors: list[str] = field(default_factory=list)
    max_errors: int = 1000

    def skip(self, err: Exception) -> None:
        self.skipped += 1
        if len(self.errors) < self.max_errors:
            self.errors.append(str(err))
        log.warning("skipping bad input: %s", err)

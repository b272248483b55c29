"""Objectron's split index files and the category of a file from its path.

Index files: ``index/{class}_annotations_train`` and ``index/{class}_annotations_test``, one
``class/batch-i/j`` per line (the official 80/20 split **by video**).
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable
from pathlib import Path
from typing import Literal

from catpose.data.errors import DataFormatError
from catpose.structures import CATEGORIES

Split = Literal["train", "test"]

SHARD_NAME = re.compile(r"^(?P<cls>[a-z_]+?)_(?P<split>train|test|val)-\d+-of-\d+$")
_SEQ_ID = re.compile(r"^(?P<cls>[a-z_]+)/batch-\d+/\d+$")


def category_from_path(path: str | os.PathLike) -> str | None:
    """The category a file belongs to, from its directory or shard name; None if unknown.

    ``…/records_shuffled/cup/cup_train-00000-of-00004`` → ``"cup"``;
    ``…/annotations/chair/batch-3/12.pbdata`` → ``"chair"``. Objectron's raw ``Object.category``
    strings are sometimes wrong, so the directory name wins.
    """
    p = Path(path)
    m = SHARD_NAME.match(p.name)
    if m and m["cls"] in CATEGORIES:
        return m["cls"]
    for part in reversed(p.parts):
        if part in CATEGORIES:
            return part
    return None


def split_from_path(path: str | os.PathLike) -> str | None:
    """``"train"``/``"test"``/``"val"`` from a shard name like ``cup_test-00000-of-00002``."""
    m = SHARD_NAME.match(Path(path).name)
    return m["split"] if m else None


def category_from_sequence_id(sequence_id: str) -> str | None:
    """``"cup/batch-3/12"`` → ``"cup"``."""
    head = sequence_id.split("/", 1)[0]
    return head if head in CATEGORIES else None


def index_path(root: str | os.PathLike, category: str, split: Split) -> Path:
    """``root/index/{category}_annotations_{split}``."""
    return Path(root) / "index" / f"{category}_annotations_{split}"


def read_index(path: str | os.PathLike) -> list[str]:
    """Sequence ids listed in one index file (blank lines ignored, each checked)."""
    out: list[str] = []
    with open(path, encoding="utf-8") as f:
        for lineno, line in enumerate(f, 1):
            s = line.strip()
            if not s:
                continue
            if not _SEQ_ID.match(s):
                raise DataFormatError(
                    f"{path}: line {lineno}: expected 'class/batch-i/j', got {s!r}"
                )
            out.append(s)
    return out


def write_index(
    root: str | os.PathLike, category: str, split: Split, sequence_ids: Iterable[str]
) -> Path:
    """Write ``index/{category}_annotations_{split}`` under ``root``; returns its path."""
    p = index_path(root, category, split)
    p.parent.mkdir(parents=True, exist_ok=True)
    ids = list(sequence_ids)
    for s in ids:
        if not _SEQ_ID.match(s):
            raise ValueError(f"sequence id {s!r}: expected 'class/batch-i/j'")
    p.write_text("".join(s + "\n" for s in ids), encoding="utf-8")
    return p


def find_index_dir(path: str | os.PathLike) -> Path | None:
    """The ``index/`` folder in ``path`` or one of its parents, if any."""
    p = Path(path).resolve()
    for d in [p, *p.parents]:
        if (d / "index").is_dir():
            return d / "index"
    return None


def load_split(path: str | os.PathLike, split: Split) -> set[str] | None:
    """Sequence ids of ``split`` from the index files found at or above ``path`` (None if none)."""
    d = find_index_dir(path)
    if d is None:
        return None
    files = sorted(d.glob(f"*_annotations_{split}"))
    if not files:
        return None
    ids: set[str] = set()
    for f in files:
        ids.update(read_index(f))
    return ids

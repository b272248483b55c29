"""Atomic output files: a result is either complete or absent, never half-written.

Every command that writes a result (JSON Lines, reports, overlays, ONNX exports) goes through
these helpers:

- :func:`atomic_path` yields a temporary path in the destination's folder for a writer that
  takes a file name (OpenCV, ONNX, matplotlib); on success it is renamed over the destination
  with ``os.replace`` (atomic on POSIX and Windows within one file system); on any error,
  ``KeyboardInterrupt`` included, it is removed and the destination is left as it was.
- :func:`atomic_open` does the same for a file object; :func:`write_text_atomic` /
  :func:`write_bytes_atomic` for a whole string or byte string.
- :func:`staged_dir` collects the several files of one command in a hidden folder next to the
  output folder and publishes them only when the command succeeds, so a command that fails
  half-way (a corrupt image, a truncated shard, Ctrl-C) leaves neither its new files nor a
  mixture of new and old ones.

Example:
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "a.txt"
    >>> with atomic_open(out) as f:
    ...     _ = f.write("done\\n")
    >>> out.read_text()
    'done\\n'
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO

__all__ = [
    "OutputPathError",
    "atomic_open",
    "atomic_path",
    "check_output_dir",
    "check_output_file",
    "staged_dir",
    "write_bytes_atomic",
    "write_text_atomic",
]

_FILE_MODE = 0o644  # mkstemp creates 0600; results are meant to be shared like any other file


class OutputPathError(ValueError):
    """An output path cannot be used (a folder where a file is expected, or the reverse)."""


def check_output_file(path: str | os.PathLike, what: str = "output") -> Path:
    """``path`` as a Path, refusing an existing folder (raises :class:`OutputPathError`)."""
    path = Path(path)
    if path.is_dir():
        raise OutputPathError(f"{what} {path}: is an existing folder; expected a file name")
    for parent in path.parents:
        if parent.exists() and not parent.is_dir():
            raise OutputPathError(f"{what} {path}: {parent} is a file, not a folder")
    return path


def check_output_dir(path: str | os.PathLike, what: str = "output") -> Path:
    """``path`` as a Path, refusing an existing non-folder (raises :class:`OutputPathError`)."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise OutputPathError(
            f"{what} {path}: is an existing file; expected a folder (created if missing)"
        )
    for parent in path.parents:
        if parent.exists() and not parent.is_dir():
            raise OutputPathError(f"{what} {path}: {parent} is a file, not a folder")
    return path


def _fsync(path: str) -> None:
    with open(path, "rb") as f:
        os.fsync(f.fileno())


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, durable: bool = True) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; it becomes ``path`` only if the block succeeds.

    The temporary name keeps ``path``'s suffix (``.a.png.tmpXXXX.png``) so writers that choose
    the encoder by extension (``cv2.imwrite``) still work. Parent folders are created.
    ``durable`` fsyncs the file before the rename. Files a writer put beside the temporary
    path (``<tmp>.data`` and the like) are removed too.
    """
    path = check_output_file(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.tmp", suffix=path.suffix, dir=path.parent)
    except OSError as exc:
        raise OutputPathError(f"{path}: cannot write in {path.parent} ({exc.strerror})") from None
    os.close(fd)
    try:
        yield Path(tmp)
        if durable:
            _fsync(tmp)
        os.chmod(tmp, _FILE_MODE)
        os.replace(tmp, path)
    finally:
        for leftover in path.parent.glob(Path(tmp).name + "*"):
            with contextlib.suppress(OSError):
                leftover.unlink()


@contextlib.contextmanager
def atomic_open(
    path: str | os.PathLike, mode: str = "w", *, encoding: str | None = "utf-8",
    durable: bool = True,
) -> Iterator[IO]:
    """``open(path, mode)`` whose result appears at ``path`` only when the block succeeds.

    ``mode`` is ``"w"`` (text, ``encoding``) or ``"wb"``.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_open: mode must be 'w' or 'wb', got {mode!r}")
    with atomic_path(path, durable=False) as tmp:
        kwargs = {"encoding": encoding} if mode == "w" else {}
        with open(tmp, mode, **kwargs) as f:
            yield f
            f.flush()
            if durable:
                os.fsync(f.fileno())


def write_text_atomic(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically; returns the path."""
    with atomic_open(path, "w", encoding=encoding) as f:
        f.write(text)
    return Path(path)


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns the path."""
    with atomic_open(path, "wb", encoding=None) as f:
        f.write(data)
    return Path(path)


@contextlib.contextmanager
def staged_dir(
    out_dir: str | os.PathLike, *, replace_dirs: tuple[str, ...] = ()
) -> Iterator[Path]:
    """Yield a hidden staging folder; its files are moved into ``out_dir`` if the block succeeds.

    The staging folder is a sibling of ``out_dir`` (same file system, so every move is an
    ``os.replace``). On success each staged file replaces its namesake in ``out_dir`` (other
    files there are kept), except that each sub-folder named in ``replace_dirs`` (e.g.
    ``"overlays"``) replaces the old one as a whole, so no stale file of an earlier run stays
    in it. On failure the staging folder is deleted and ``out_dir`` is untouched (not even
    created).
    """
    out = check_output_dir(out_dir)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp", dir=out.parent))
    except OSError as exc:
        raise OutputPathError(f"{out}: cannot write in {out.parent} ({exc.strerror})") from None
    try:
        yield stage
        _publish(stage, out, replace_dirs)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def _publish(stage: Path, out: Path, replace_dirs: tuple[str, ...]) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for name in replace_dirs:
        new = stage / name
        if not new.is_dir():
            continue
        old = out / name
        if old.exists():
            trash = Path(tempfile.mkdtemp(prefix=f".{name}.old", dir=out))
            os.replace(old, trash / name)
            os.replace(new, old)
            shutil.rmtree(trash, ignore_errors=True)
        else:
            os.replace(new, old)
    for src in sorted(p for p in stage.rglob("*") if p.is_file()):
        dst = out / src.relative_to(stage)
        dst.parent.mkdir(parents=True, exist_ok=True)
        os.chmod(src, _FILE_MODE)
        os.replace(src, dst)

"""Typed access to ``tf.train.Feature`` maps (Example features, SequenceExample frames).

The one protobuf varint reader (:func:`read_varint`, bounds-checked) serves the readers that
peek at record headers without parsing them.

Writing: :func:`fill_feature` puts bytes / floats / ints into one ``Feature``.
Reading: :class:`FeatureView` wraps a ``name -> Feature`` mapping and returns numpy arrays,
raising :class:`~catpose.data.errors.DataFormatError` that names the record (``where``), the
feature and what was expected when a feature is missing or of the wrong kind.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Literal

import numpy as np

from catpose.data.errors import DataFormatError
from catpose.data.proto import example_pb2

FeatureKind = Literal["bytes", "float", "int64"]

__all__ = ["FeatureKind", "FeatureView", "example_pb2", "fill_feature", "read_varint"]


def read_varint(buf: bytes, pos: int) -> tuple[int, int]:
    """A protobuf base-128 varint at ``buf[pos:]`` → (value, position after it).

    Raises:
        IndexError: the varint runs past the end of ``buf`` (a truncated header).
    """
    value, shift = 0, 0
    while pos < len(buf):
        b = buf[pos]
        pos += 1
        value |= (b & 0x7F) << shift
        if not b & 0x80:
            return value, pos
        shift += 7
    raise IndexError("varint runs past the buffer")


def _as_bytes(v) -> bytes:
    return v.encode("utf-8") if isinstance(v, str) else bytes(v)


def fill_feature(feature: example_pb2.Feature, kind: FeatureKind, values) -> None:
    """Set ``feature`` to a list of ``kind`` values (a scalar is a list of one)."""
    if kind == "bytes":
        vals = [values] if isinstance(values, (bytes, str, bytearray)) else values
        feature.bytes_list.value.extend(_as_bytes(v) for v in vals)
    elif kind == "float":
        arr = np.asarray(values, dtype=np.float32).reshape(-1)
        feature.float_list.SetInParent()
        feature.float_list.value.extend(arr.tolist())
    elif kind == "int64":
        arr = np.asarray(values).reshape(-1)
        if arr.size and not np.issubdtype(arr.dtype, np.integer):
            rounded = np.rint(arr)
            if not np.allclose(arr, rounded):
                raise ValueError(f"int64 feature: got non-integer values {arr[:4].tolist()}")
            arr = rounded
        feature.int64_list.SetInParent()
        feature.int64_list.value.extend(int(v) for v in arr.astype(np.int64).tolist())
    else:  # pragma: no cover - guarded by the Literal
        raise ValueError(f"unknown feature kind {kind!r}")


def fill_features(feature_map, values: Mapping[str, tuple[FeatureKind, object]]) -> None:
    """Fill a protobuf ``map<string, Feature>`` from ``{name: (kind, values)}``."""
    for name, (kind, vals) in values.items():
        fill_feature(feature_map[name], kind, vals)


_KIND_FIELD = {"bytes": "bytes_list", "float": "float_list", "int64": "int64_list"}


class FeatureView:
    """Read-only typed view of ``name -> Feature`` for one frame.

    Args:
        features: mapping of feature name to ``tf.train.Feature`` (e.g. ``example.features.feature``).
        where: prefix for error messages (``"shard: record 3 at byte 1024"``).
    """

    def __init__(self, features: Mapping[str, example_pb2.Feature], where: str) -> None:
        self._features = features
        self.where = where

    def has(self, name: str) -> bool:
        if name not in self._features:
            return False
        return self._features[name].WhichOneof("kind") is not None

    def names(self) -> Iterable[str]:
        return self._features.keys()

    def error(self, message: str) -> DataFormatError:
        return DataFormatError(f"{self.where}: {message}")

    def _get(self, name: str, kind: FeatureKind):
        if name not in self._features:
            raise self.error(f"missing feature {name!r}")
        feat = self._features[name]
        got = feat.WhichOneof("kind")
        want = _KIND_FIELD[kind]
        if got is None:
            raise self.error(f"missing feature {name!r} (empty Feature)")
        if got != want:
            raise self.error(f"feature {name!r}: expected {want}, got {got}")
        return getattr(feat, want).value

    def floats(self, name: str, size: int | None = None) -> np.ndarray:
        """(N,) float64 values of float feature ``name``; ``size`` checks the count."""
        arr = np.asarray(self._get(name, "float"), dtype=np.float64)
        if size is not None and arr.size != size:
            raise self.error(f"feature {name!r}: expected {size} floats, got {arr.size}")
        return arr

    def ints(self, name: str, size: int | None = None) -> np.ndarray:
        """(N,) int64 values of int64 feature ``name``."""
        arr = np.asarray(self._get(name, "int64"), dtype=np.int64)
        if size is not None and arr.size != size:
            raise self.error(f"feature {name!r}: expected {size} int64 values, got {arr.size}")
        return arr

    def scalar_int(self, name: str) -> int:
        """The single int64 value of feature ``name``."""
        return int(self.ints(name, size=1)[0])

    def bytes_list(self, name: str) -> list[bytes]:
        return list(self._get(name, "bytes"))

    def scalar_bytes(self, name: str) -> bytes:
        """The single bytes value of feature ``name``."""
        vals = self._get(name, "bytes")
        if len(vals) != 1:
            raise self.error(f"feature {name!r}: expected 1 bytes value, got {len(vals)}")
        return vals[0]

    def text(self, name: str, default: str | None = None) -> str:
        if default is not None and not self.has(name):
            return default
        return self.scalar_bytes(name).decode("utf-8", errors="replace")

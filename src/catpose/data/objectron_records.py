"""Objectron's record forms: TFRecord shards of tf.train.Example and tf.train.SequenceExample.

- ``v1/records_shuffled/{class}/{class}_{split}-NNNNN-of-NNNNN``: one ``Example`` per frame.
- ``v1/sequences/{class}/…``: one ``SequenceExample`` per video; context ``sequence_id``
  (bytes) and ``count`` (int64); every per-frame feature below is a ``FeatureList`` with one
  ``Feature`` per frame.

Per-frame features (what the reader checks: ``docs/formats.md``): ``image/encoded``,
``image/filename`` (the sequence id ``class/batch-i/j``), ``image/format``, ``image/id`` (frame index),
``image/width``, ``image/height``, ``image/channels``, ``image/timestamp`` (µs),
``instance_num``, ``point_num`` (9 per instance), ``point_2d`` (per instance 9 × [x, y, depth],
normalised), ``point_3d`` (9 × [x, y, z], Objectron camera frame, metres), ``object/name``,
``object/translation`` (3), ``object/orientation`` (3x3 row-major), ``object/scale`` (3) — the
object pose in the Objectron camera frame —, ``object/visibility``, ``camera/intrinsics`` (3x3,
landscape sensor), ``camera/projection`` (4x4 OpenGL, landscape), ``camera/view`` (4x4
world→camera), ``camera/extrinsics`` (4x4 camera→world), ``plane/center``, ``plane/normal``
(camera frame).

catpose extras (absent from Objectron, ignored when absent): ``object/mug`` (int64 per
instance: a cup with a handle, so not symmetric), ``object/instance_id`` (bytes per instance:
the synthetic instance, for instance-disjoint splits) and ``object/id`` (int64 per instance).

Reading yields :class:`catpose.structures.Sample` with the image in RGB, the camera in portrait
OpenCV pixels and each pose converted to the OpenCV frame (``R_cv = M·R_gl``, ``t_cv = M·t_gl``).
"""

from __future__ import annotations

import logging
import os
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path

import numpy as np
from google.protobuf.message import DecodeError

from catpose.data.errors import DataFormatError, ReadStats
from catpose.data.example_proto import FeatureKind, FeatureView, fill_feature, fill_features
from catpose.data.frame_codec import (
    camera_to_landscape_K,
    decode_image,
    decode_object,
    encode_image,
    encode_object_points,
    landscape_projection_matrix,
    pose_gl,
    resolve_camera,
)
from catpose.data.index import category_from_path, category_from_sequence_id
from catpose.data.proto import example_pb2
from catpose.data.tfrecord import Record, TFRecordWriter, iter_records, read_record_at
from catpose.structures import CATEGORIES, Plane, Sample

log = logging.getLogger(__name__)

__all__ = [
    "decode_example",
    "decode_sequence_example",
    "encode_example",
    "encode_sequence_example",
    "frame_features",
    "iter_example_shard",
    "iter_sequence_shard",
    "iter_sequences",
    "parse_frame",
    "read_example_at",
    "record_kind",
    "write_example_shard",
    "write_sequence_shard",
]

#: Features every frame must have.
REQUIRED_FEATURES = ("image/encoded", "instance_num", "point_2d", "point_3d")


# ============================================================================ writing
def frame_features(
    sample: Sample, image_format: str = "png"
) -> dict[str, tuple[FeatureKind, object]]:
    """All per-frame features of ``sample``: ``{name: (kind, values)}``."""
    cam = sample.camera
    n = len(sample.objects)
    p2d, p3d, names, trans, orient, scale, vis, mug, inst, oid = ([] for _ in range(10))
    for obj in sample.objects:
        a, b = encode_object_points(obj, cam)
        p2d.append(a)
        p3d.append(b)
        R_gl, t_gl = pose_gl(obj)
        names.append(obj.category)
        trans.append(t_gl)
        orient.append(R_gl.reshape(-1))
        scale.append(obj.scale)
        vis.append(obj.visibility)
        mug.append(int(obj.mug))
        inst.append(obj.instance_id)
        oid.append(obj.object_id)
    T_wc = sample.T_world_from_cam if sample.T_world_from_cam is not None else np.eye(4)
    T_wc = np.asarray(T_wc, dtype=np.float64).reshape(4, 4)
    fmt = "jpeg" if image_format.lower() in ("jpeg", "jpg") else image_format.lower()
    feats: dict[str, tuple[FeatureKind, object]] = {
        "image/encoded": ("bytes", encode_image(sample.image, fmt)),
        "image/filename": ("bytes", sample.sequence_id),
        "image/format": ("bytes", fmt),
        "image/id": ("int64", [sample.frame_id]),
        "image/width": ("int64", [cam.width]),
        "image/height": ("int64", [cam.height]),
        "image/channels": ("int64", [3]),
        "image/timestamp": ("int64", [int(round(sample.timestamp_us))]),
        "instance_num": ("int64", [n]),
        "point_num": ("int64", [9] * n),
        "point_2d": ("float", np.concatenate(p2d).reshape(-1) if n else []),
        "point_3d": ("float", np.concatenate(p3d).reshape(-1) if n else []),
        "object/name": ("bytes", names),
        "object/translation": ("float", np.concatenate(trans) if n else []),
        "object/orientation": ("float", np.concatenate(orient) if n else []),
        "object/scale": ("float", np.concatenate(scale) if n else []),
        "object/visibility": ("float", vis),
        "object/mug": ("int64", mug),
        "object/instance_id": ("bytes", inst),
        "object/id": ("int64", oid),
        "camera/intrinsics": ("float", camera_to_landscape_K(cam).reshape(-1)),
        "camera/projection": ("float", landscape_projection_matrix(cam).reshape(-1)),
        "camera/view": ("float", np.linalg.inv(T_wc).reshape(-1)),
        "camera/extrinsics": ("float", T_wc.reshape(-1)),
    }
    if sample.plane is not None:
        feats["plane/center"] = ("float", sample.plane.center_gl)
        feats["plane/normal"] = ("float", sample.plane.normal_gl)
    return feats


def encode_example(sample: Sample, image_format: str = "png") -> bytes:
    """Serialised ``tf.train.Example`` of one frame."""
    ex = example_pb2.Example()
    fill_features(ex.features.feature, frame_features(sample, image_format))
    return ex.SerializeToString(deterministic=True)


def encode_sequence_example(samples: Sequence[Sample], image_format: str = "png") -> bytes:
    """Serialised ``tf.train.SequenceExample`` of one video (frames in the given order)."""
    if not samples:
        raise ValueError("encode_sequence_example: a sequence needs at least one frame")
    seq = example_pb2.SequenceExample()
    seq_id = samples[0].sequence_id
    fill_features(
        seq.context.feature, {"sequence_id": ("bytes", seq_id), "count": ("int64", [len(samples)])}
    )
    lists = seq.feature_lists.feature_list
    per_frame = [frame_features(s, image_format) for s in samples]
    names = sorted(set().union(*(f.keys() for f in per_frame)))
    for name in names:
        fl = lists[name]
        for feats in per_frame:
            feat = fl.feature.add()
            if name in feats:
                kind, vals = feats[name]
                fill_feature(feat, kind, vals)
    return seq.SerializeToString(deterministic=True)


def write_example_shard(
    path: str | os.PathLike, samples: Iterable[Sample], image_format: str = "png"
) -> int:
    """Write one TFRecord shard of ``tf.train.Example`` (one frame each); returns frames written.

    Written to ``path + ".tmp"`` and renamed when complete, so an interrupted write never
    leaves a half shard at ``path``.
    """
    with TFRecordWriter(path) as w:
        for s in samples:
            w.write(encode_example(s, image_format))
        return w.count


def write_sequence_shard(
    path: str | os.PathLike, sequences: Iterable[Sequence[Sample]], image_format: str = "png"
) -> int:
    """Write one TFRecord shard of ``tf.train.SequenceExample`` (one video each).

    Returns the number of frames written (atomic like :func:`write_example_shard`).
    """
    frames = 0
    with TFRecordWriter(path) as w:
        for seq in sequences:
            seq = list(seq)
            w.write(encode_sequence_example(seq, image_format))
            frames += len(seq)
    return frames


# ============================================================================ reading
def _category_for(name: str | None, fallback: str | None) -> str:
    if name in CATEGORIES:
        return name
    if fallback is not None:
        return fallback
    if name:
        return name
    return "unknown"


def _optional_floats(view: FeatureView, name: str, size: int) -> np.ndarray | None:
    if not view.has(name):
        return None
    return view.floats(name, size)


def parse_frame(
    view: FeatureView,
    *,
    path_category: str | None = None,
    sequence_id: str | None = None,
    stats: ReadStats | None = None,
) -> Sample:
    """Decode one frame's features into a :class:`Sample` (errors name ``view.where``).

    The portrait camera comes from ``camera/projection`` when present, else from
    ``camera/intrinsics`` (ARKit's convention), and is checked: ``point_3d`` must reproject
    onto ``point_2d`` within 0.5 px (:func:`catpose.data.frame_codec.resolve_camera`); the
    outcome is counted in ``stats`` and a failure logged.

    Raises:
        DataFormatError: a feature is missing or malformed, the image does not decode, or the
            values make no valid camera/annotation (e.g. non-finite intrinsics).
    """
    try:
        return _parse_frame(view, path_category, sequence_id, stats)
    except DataFormatError:
        raise
    except ValueError as err:
        raise view.error(str(err)) from None


def _parse_frame(
    view: FeatureView, path_category: str | None, sequence_id: str | None, stats: ReadStats | None
) -> Sample:
    for name in REQUIRED_FEATURES:
        if not view.has(name):
            raise view.error(f"missing feature {name!r}")
    image = decode_image(view.scalar_bytes("image/encoded"), f"{view.where}")
    h, w = image.shape[:2]
    for name, got in (("image/width", w), ("image/height", h)):
        if view.has(name) and view.scalar_int(name) != got:
            raise view.error(f"{name} is {view.scalar_int(name)} but the decoded image is {w}x{h}")

    n = view.scalar_int("instance_num")
    if n < 0:
        raise view.error(f"instance_num is {n}")
    if view.has("point_num"):
        pn = view.ints("point_num", n)
        if np.any(pn != 9):
            raise view.error(f"point_num: expected 9 keypoints per instance, got {pn.tolist()}")
    p2d = view.floats("point_2d", n * 27).reshape(n, 9, 3)
    p3d = view.floats("point_3d", n * 27).reshape(n, 9, 3)
    trans = _optional_floats(view, "object/translation", n * 3)
    orient = _optional_floats(view, "object/orientation", n * 9)
    scale = _optional_floats(view, "object/scale", n * 3)
    vis = _optional_floats(view, "object/visibility", n)
    names = view.bytes_list("object/name") if view.has("object/name") else []
    mug = view.ints("object/mug", n) if view.has("object/mug") else np.zeros(n, np.int64)
    inst = view.bytes_list("object/instance_id") if view.has("object/instance_id") else []
    oids = view.ints("object/id", n) if view.has("object/id") else np.arange(n)
    if names and len(names) != n:
        raise view.error(f"object/name: expected {n} names, got {len(names)}")
    resolved = resolve_camera(
        view.floats("camera/intrinsics", 9) if view.has("camera/intrinsics") else None,
        view.floats("camera/projection", 16) if view.has("camera/projection") else None,
        w,
        h,
        [(p3d[i], p2d[i, :, :2] * np.array([w, h], dtype=np.float64)) for i in range(n)],
        view.where,
    )
    camera = resolved.camera
    if stats is not None and resolved.outcome != "unchecked":
        stats.intrinsics(resolved.outcome, resolved.message(view.where))

    seq_id = sequence_id if sequence_id is not None else view.text("image/filename", default="")
    fallback = category_from_sequence_id(seq_id) or path_category
    objects = []
    for i in range(n):
        name = names[i].decode("utf-8", errors="replace") if names else None
        objects.append(
            decode_object(
                category=_category_for(name, fallback),
                point_2d=p2d[i],
                point_3d=p3d[i],
                width=w,
                height=h,
                rotation_gl=None if orient is None else orient[9 * i : 9 * i + 9],
                translation_gl=None if trans is None else trans[3 * i : 3 * i + 3],
                scale=None if scale is None else scale[3 * i : 3 * i + 3],
                visibility=1.0 if vis is None else vis[i],
                mug=bool(mug[i]),
                object_id=int(oids[i]),
                instance_id=inst[i].decode("utf-8", errors="replace") if len(inst) == n else "",
                where=f"{view.where}, object {i}",
            )
        )
    plane = None
    if view.has("plane/center") and view.has("plane/normal"):
        c, nrm = view.floats("plane/center"), view.floats("plane/normal")
        if c.size == 3 and nrm.size == 3 and np.linalg.norm(nrm) > 1e-9:
            plane = Plane(c, nrm)
    T_wc = None
    if view.has("camera/extrinsics"):
        T_wc = view.floats("camera/extrinsics", 16).reshape(4, 4)
    return Sample(
        image=image,
        camera=camera,
        objects=tuple(objects),
        plane=plane,
        sequence_id=seq_id,
        frame_id=view.scalar_int("image/id") if view.has("image/id") else 0,
        timestamp_us=float(view.scalar_int("image/timestamp"))
        if view.has("image/timestamp")
        else 0.0,
        T_world_from_cam=T_wc,
    )


def _where(rec: Record) -> str:
    return f"{rec.path}: record {rec.index} at byte {rec.offset}"


def _parse_proto(msg, data: bytes, what: str, where: str):
    try:
        msg.ParseFromString(data)
    except DecodeError as err:
        raise DataFormatError(f"{where}: does not parse as {what} ({err})") from None
    return msg


def decode_example(
    data: bytes, where: str, path_category: str | None = None, stats: ReadStats | None = None
) -> Sample:
    """A serialised ``tf.train.Example`` → :class:`Sample` (intrinsics check counted in ``stats``)."""
    ex = _parse_proto(example_pb2.Example(), data, "tf.train.Example", where)
    if not ex.HasField("features") or not ex.features.feature:
        raise DataFormatError(f"{where}: tf.train.Example has no features (wrong proto?)")
    return parse_frame(
        FeatureView(ex.features.feature, where), path_category=path_category, stats=stats
    )


def record_kind(data: bytes) -> str:
    """``"sequence_example"`` or ``"example"`` or ``"unknown"`` for one record's bytes.

    An Example parses as a SequenceExample whose context is its features (same field 1), so a
    record is a SequenceExample only when it has ``feature_lists``.
    """
    seq = example_pb2.SequenceExample()
    try:
        seq.ParseFromString(data)
    except DecodeError:
        return "unknown"
    if seq.HasField("feature_lists") and seq.feature_lists.feature_list:
        return "sequence_example"
    if seq.HasField("context") and seq.context.feature:
        return "example"
    return "unknown"


class SequenceFrames:
    """The frames of one parsed SequenceExample, each viewed on demand.

    ``len(frames)`` is the frame count; ``frames.view(i)`` is frame ``i``'s
    ``name -> Feature`` view (built only when asked for: cheap random access).
    """

    def __init__(self, seq: example_pb2.SequenceExample, where: str) -> None:
        ctx = FeatureView(seq.context.feature, where)
        self.sequence_id = ctx.text("sequence_id", default="")
        self._lists = [(name, fl.feature) for name, fl in seq.feature_lists.feature_list.items()]
        self._seq = seq  # keeps the feature lists alive
        self.where = where
        lists = dict(self._lists)
        if "image/encoded" not in lists:
            raise DataFormatError(f"{where}: missing feature list 'image/encoded'")
        self.count = len(lists["image/encoded"])
        if ctx.has("count") and ctx.scalar_int("count") != self.count:
            raise DataFormatError(
                f"{where}: context count is {ctx.scalar_int('count')} but 'image/encoded' has "
                f"{self.count} frames"
            )

    def __len__(self) -> int:
        return self.count

    def view(self, i: int) -> FeatureView:
        frame = {name: feats[i] for name, feats in self._lists if i < len(feats)}
        return FeatureView(frame, f"{self.where} (sequence {self.sequence_id!r}), frame {i}")


def parse_sequence_example(data: bytes, where: str) -> SequenceFrames:
    """A serialised ``tf.train.SequenceExample`` → :class:`SequenceFrames` (images not decoded)."""
    seq = _parse_proto(example_pb2.SequenceExample(), data, "tf.train.SequenceExample", where)
    if not seq.HasField("feature_lists") or not seq.feature_lists.feature_list:
        raise DataFormatError(
            f"{where}: tf.train.SequenceExample has no feature_lists (wrong proto?)"
        )
    return SequenceFrames(seq, where)


def decode_sequence_example(
    data: bytes,
    where: str,
    path_category: str | None = None,
    *,
    skip_bad: bool = False,
    stats: ReadStats | None = None,
) -> Iterator[Sample]:
    """A serialised ``tf.train.SequenceExample`` → its frames as :class:`Sample` (in order)."""
    frames = parse_sequence_example(data, where)
    seq_id = frames.sequence_id
    for i in range(len(frames)):
        view = frames.view(i)
        try:
            yield parse_frame(
                view, path_category=path_category, sequence_id=seq_id or None, stats=stats
            )
        except DataFormatError as err:
            if not skip_bad:
                raise
            (stats or ReadStats()).skip(err)


def iter_example_shard(
    path: str | os.PathLike, *, skip_bad: bool = False, stats: ReadStats | None = None
) -> Iterator[Sample]:
    """Stream the frames of one ``tf.train.Example`` shard (one record in memory at a time)."""
    stats = stats if stats is not None else ReadStats()
    cat = category_from_path(path)
    for rec in iter_records(path, skip_bad=skip_bad, stats=stats):
        try:
            sample = decode_example(rec.data, _where(rec), cat, stats)
        except DataFormatError as err:
            if not skip_bad:
                raise
            stats.skip(err)
            continue
        stats.frames += 1
        yield sample


def iter_sequences(
    path: str | os.PathLike, *, skip_bad: bool = False, stats: ReadStats | None = None
) -> Iterator[list[Sample]]:
    """Stream the videos of one ``tf.train.SequenceExample`` shard, one list of frames each."""
    stats = stats if stats is not None else ReadStats()
    cat = category_from_path(path)
    for rec in iter_records(path, skip_bad=skip_bad, stats=stats):
        try:
            frames = list(
                decode_sequence_example(rec.data, _where(rec), cat, skip_bad=skip_bad, stats=stats)
            )
        except DataFormatError as err:
            if not skip_bad:
                raise
            stats.skip(err)
            continue
        stats.frames += len(frames)
        yield frames


def iter_sequence_shard(
    path: str | os.PathLike, *, skip_bad: bool = False, stats: ReadStats | None = None
) -> Iterator[Sample]:
    """Stream the frames of one ``tf.train.SequenceExample`` shard (one video in memory at a time)."""
    for frames in iter_sequences(path, skip_bad=skip_bad, stats=stats):
        yield from frames


def read_example_at(f, path: str | os.PathLike, offset: int, index: int | None = None) -> Sample:
    """Random access: the ``tf.train.Example`` record at byte ``offset`` of open shard ``f``."""
    path_s = str(path)
    data = read_record_at(f, path_s, offset, index)
    where = (
        f"{path_s}: record {index} at byte {offset}"
        if index is not None
        else f"{path_s}: record at byte {offset}"
    )
    return decode_example(data, where, category_from_path(Path(path_s)))


def read_sequence_at(
    f, path: str | os.PathLike, offset: int, index: int | None = None
) -> list[Sample]:
    """Random access: all frames of the ``SequenceExample`` record at byte ``offset``."""
    path_s = str(path)
    data = read_record_at(f, path_s, offset, index)
    where = (
        f"{path_s}: record {index} at byte {offset}"
        if index is not None
        else f"{path_s}: record at byte {offset}"
    )
    return list(decode_sequence_example(data, where, category_from_path(Path(path_s))))

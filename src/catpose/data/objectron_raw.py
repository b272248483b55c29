"""Objectron's raw form: annotation ``Sequence`` + video + AR geometry stream (the reader; the
writer is :mod:`catpose.data.objectron_raw_writer`).

Layout under a root folder::

    annotations/{class}/batch-i/j.pbdata        one ``Sequence`` message
    videos/{class}/batch-i/j/video.MOV          the frames (portrait after decoding)
    videos/{class}/batch-i/j/geometry.pbdata    ``[uint32 LE length][ARFrame bytes]`` per frame

``Sequence.objects`` hold each box in the **world** frame (``rotation`` 3x3 row-major,
``translation``, ``scale``); each ``FrameAnnotation`` holds the frame's ``ARCamera``
(``transform`` camera→world, ``view_matrix`` world→camera, landscape ``intrinsics``), the ground
plane in the camera frame, and per object the 9 keypoints (``point_3d`` in the Objectron camera
frame, ``point_2d`` normalised [x, y, depth]). The object pose in the camera frame is
``view_matrix · M_object_to_world``. The category comes from the directory name (Objectron's raw
``Object.category`` strings are sometimes wrong).

catpose specifics (documented, absent from Objectron): an ``Object.category`` of ``"mug"`` marks
a cup with a handle; the object's ``instance_id`` is read back as ``"{sequence_id}/{object id}"``
(the raw form has no instance field). Annotation ``frame_id`` is the 0-based index of the frame
in the video; a video that decodes landscape is rotated 90° clockwise to portrait (the stream's
rotation metadata, when present, decides the direction).
"""

from __future__ import annotations

import logging
import os
import struct
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from google.protobuf.message import DecodeError

from catpose.data.errors import DataFormatError, ReadStats
from catpose.data.frame_codec import (
    decode_object,
    resolve_camera,
)
from catpose.data.index import category_from_path
from catpose.data.proto import a_r_capture_metadata_pb2 as ar_pb2
from catpose.data.proto import annotation_data_pb2 as ann_pb2
from catpose.data.proto import object_pb2
from catpose.geometry.se3 import rigid_inverse
from catpose.structures import Plane, Sample

log = logging.getLogger(__name__)

__all__ = [
    "RawSequencePaths",
    "iter_geometry",
    "iter_raw_sequence",
    "raw_paths_for_annotation",
    "read_sequence_proto",
]


@dataclass(frozen=True)
class RawSequencePaths:
    """The three files of one raw sequence."""

    annotation: Path
    video: Path
    geometry: Path


def raw_paths_for_annotation(annotation: str | os.PathLike) -> RawSequencePaths:
    """``root/annotations/c/batch-i/j.pbdata`` → its video and geometry paths under ``root/videos``."""
    a = Path(annotation)
    parts = a.parts
    if "annotations" not in parts:
        raise DataFormatError(
            f"{a}: a raw annotation file must lie under 'annotations/{{class}}/batch-i/' "
            "(next to a 'videos/' folder)"
        )
    k = len(parts) - 1 - parts[::-1].index("annotations")
    root = Path(*parts[:k]) if k else Path(".")
    rel = Path(*parts[k + 1 :]).with_suffix("")
    vdir = root / "videos" / rel
    return RawSequencePaths(a, vdir / "video.MOV", vdir / "geometry.pbdata")


def raw_paths(
    root: str | os.PathLike, category: str, batch: int | str, index: int | str
) -> RawSequencePaths:
    root = Path(root)
    b = batch if str(batch).startswith("batch-") else f"batch-{batch}"
    return RawSequencePaths(
        root / "annotations" / category / b / f"{index}.pbdata",
        root / "videos" / category / b / str(index) / "video.MOV",
        root / "videos" / category / b / str(index) / "geometry.pbdata",
    )


# ============================================================================ reading
def read_sequence_proto(path: str | os.PathLike) -> ann_pb2.Sequence:
    """Parse one annotation file; raises DataFormatError naming the file."""
    data = Path(path).read_bytes()
    seq = ann_pb2.Sequence()
    try:
        seq.ParseFromString(data)
    except DecodeError as err:
        raise DataFormatError(f"{path}: does not parse as an Objectron Sequence ({err})") from None
    if not seq.frame_annotations and data:
        raise DataFormatError(f"{path}: Sequence has no frame_annotations (wrong proto?)")
    return seq


def iter_geometry(path: str | os.PathLike) -> Iterator[ar_pb2.ARFrame]:
    """Stream the ``ARFrame`` messages of a ``geometry.pbdata`` file."""
    with open(path, "rb", buffering=1 << 20) as f:
        k, offset = 0, 0
        while True:
            head = f.read(4)
            if not head:
                return
            if len(head) < 4:
                raise DataFormatError(
                    f"{path}: frame {k} at byte {offset}: truncated length ({len(head)} of 4 bytes)"
                )
            (n,) = struct.unpack("<I", head)
            data = f.read(n)
            if len(data) < n:
                raise DataFormatError(
                    f"{path}: frame {k} at byte {offset}: truncated ARFrame (length {n}, {len(data)} bytes left)"
                )
            msg = ar_pb2.ARFrame()
            try:
                msg.ParseFromString(data)
            except DecodeError as err:
                raise DataFormatError(
                    f"{path}: frame {k} at byte {offset}: does not parse as ARFrame ({err})"
                ) from None
            yield msg
            offset += 4 + n
            k += 1


class VideoFrames:
    """Sequential access to the frames of a video by index (decodes forward, reopens to go back).

    ``frame(i)`` returns (H, W, 3) uint8 RGB, portrait; raises DataFormatError if the video is
    shorter than ``i + 1`` frames.
    """

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        self._container = None
        self._iter = None
        self._next = 0
        self._rotation = 0

    def _open(self) -> None:
        import av

        self.close()
        if not self.path.is_file():
            raise DataFormatError(f"{self.path}: video file not found")
        try:
            self._container = av.open(str(self.path))
            stream = self._container.streams.video[0]
        except (av.error.FFmpegError, IndexError) as err:
            raise DataFormatError(f"{self.path}: cannot open as a video ({err})") from None
        stream.thread_count = (
            1  # no decoder threads: a forked DataLoader worker must not inherit any
        )
        self._iter = self._container.decode(stream)
        self._next = 0

    def frame(self, i: int) -> np.ndarray:
        import av

        if self._iter is None or i < self._next:
            self._open()
        try:
            while True:
                try:
                    fr = next(self._iter)
                except StopIteration:
                    raise DataFormatError(
                        f"{self.path}: video has only {self._next} frames, frame {i} is annotated"
                    ) from None
                k = self._next
                self._next += 1
                if k == i:
                    return self._to_portrait(fr)
        except av.error.FFmpegError as err:
            raise DataFormatError(f"{self.path}: frame {i}: does not decode ({err})") from None

    def _to_portrait(self, fr) -> np.ndarray:
        # threads=1: swscale's slice threads would not survive a fork into a DataLoader worker.
        img = fr.reformat(format="rgb24", threads=1).to_ndarray()
        h, w = img.shape[:2]
        if w > h:
            rot = getattr(fr, "rotation", 0) or 0
            code = cv2.ROTATE_90_COUNTERCLOCKWISE if rot in (90, -270) else cv2.ROTATE_90_CLOCKWISE
            img = cv2.rotate(img, code)
        return np.ascontiguousarray(img)

    def close(self) -> None:
        if self._container is not None:
            self._container.close()
        self._container, self._iter = None, None

    def __del__(self) -> None:  # pragma: no cover - best effort
        try:
            self.close()
        except Exception:
            pass


def objects_by_id(seq: ann_pb2.Sequence, where: str) -> dict[int, object_pb2.Object]:
    out = {}
    for o in seq.objects:
        if len(o.rotation) != 9 or len(o.translation) != 3 or len(o.scale) != 3:
            raise DataFormatError(
                f"{where}: object {o.id}: expected rotation (9), translation (3), scale (3), got "
                f"{len(o.rotation)}, {len(o.translation)}, {len(o.scale)}"
            )
        out[o.id] = o
    return out


def _view_matrix(cam: ar_pb2.ARCamera, where: str) -> np.ndarray | None:
    if len(cam.view_matrix) == 16:
        return np.asarray(cam.view_matrix, dtype=np.float64).reshape(4, 4)
    if len(cam.transform) == 16:
        return rigid_inverse(np.asarray(cam.transform, dtype=np.float64).reshape(4, 4))
    return None


def decode_frame_annotation(
    fa: ann_pb2.FrameAnnotation,
    image: np.ndarray,
    *,
    objects: Mapping[int, object_pb2.Object],
    category: str,
    sequence_id: str,
    where: str,
    fallback_camera: ar_pb2.ARCamera | None = None,
    stats: ReadStats | None = None,
) -> Sample:
    """One ``FrameAnnotation`` + its decoded video frame → :class:`Sample`.

    The portrait camera comes from the ARCamera's ``projection_matrix`` when it has one, else
    from its ``intrinsics``, checked against the keypoints (as for the record forms:
    :func:`catpose.data.frame_codec.resolve_camera`; the outcome counted in ``stats``).
    """
    try:
        return _decode_frame_annotation(
            fa, image, objects, category, sequence_id, where, fallback_camera, stats
        )
    except DataFormatError:
        raise
    except ValueError as err:
        raise DataFormatError(f"{where}: {err}") from None


def _decode_frame_annotation(
    fa, image, objects, category, sequence_id, where, fallback_camera, stats
) -> Sample:
    h, w = image.shape[:2]
    cam_msg = (
        fa.camera if fa.HasField("camera") and len(fa.camera.intrinsics) == 9 else fallback_camera
    )
    if cam_msg is None or len(cam_msg.intrinsics) != 9:
        raise DataFormatError(
            f"{where}: no camera intrinsics (9 values) in the annotation or geometry.pbdata"
        )
    V = _view_matrix(cam_msg, where)
    objs = []
    kp_pairs = []
    for k, oa in enumerate(fa.annotations):
        kps = sorted(oa.keypoints, key=lambda kp: kp.id)
        if len(kps) != 9:
            raise DataFormatError(
                f"{where}: object {oa.object_id}: expected 9 keypoints, got {len(kps)}"
            )
        p2 = np.array([[kp.point_2d.x, kp.point_2d.y, kp.point_2d.depth] for kp in kps])
        p3 = np.array([[kp.point_3d.x, kp.point_3d.y, kp.point_3d.z] for kp in kps])
        kp_pairs.append((p3, p2[:, :2] * np.array([w, h], dtype=np.float64)))
        o = objects.get(oa.object_id)
        R = t = s = None
        mug = False
        if o is not None:
            s = np.asarray(o.scale, dtype=np.float64)
            mug = o.category.strip().lower() == "mug"
            if V is not None:
                R = V[:3, :3] @ np.asarray(o.rotation, dtype=np.float64).reshape(3, 3)
                t = V[:3, :3] @ np.asarray(o.translation, dtype=np.float64) + V[:3, 3]
        objs.append(
            decode_object(
                category=category,
                point_2d=p2,
                point_3d=p3,
                width=w,
                height=h,
                rotation_gl=R,
                translation_gl=t,
                scale=s,
                visibility=oa.visibility,
                mug=mug,
                object_id=oa.object_id,
                instance_id=f"{sequence_id}/{oa.object_id}",
                where=f"{where}, object {k}",
            )
        )
    P = cam_msg.projection_matrix
    resolved = resolve_camera(
        np.asarray(cam_msg.intrinsics, dtype=np.float64),
        np.asarray(P, dtype=np.float64) if len(P) == 16 else None,
        w,
        h,
        kp_pairs,
        where,
    )
    camera = resolved.camera
    if stats is not None and resolved.outcome != "unchecked":
        stats.intrinsics(resolved.outcome, resolved.message(where))
    plane = None
    if (
        len(fa.plane_center) == 3
        and len(fa.plane_normal) == 3
        and np.linalg.norm(fa.plane_normal) > 1e-9
    ):
        plane = Plane(np.asarray(fa.plane_center), np.asarray(fa.plane_normal))
    T_wc = (
        np.asarray(cam_msg.transform, dtype=np.float64).reshape(4, 4)
        if len(cam_msg.transform) == 16
        else None
    )
    return Sample(
        image=image,
        camera=camera,
        objects=tuple(objs),
        plane=plane,
        sequence_id=sequence_id,
        frame_id=int(fa.frame_id),
        timestamp_us=float(fa.timestamp) * 1e6,
        T_world_from_cam=T_wc,
    )


def sequence_id_for(annotation: str | os.PathLike) -> str:
    """``…/annotations/cup/batch-3/12.pbdata`` → ``"cup/batch-3/12"``."""
    a = Path(annotation)
    return f"{a.parent.parent.name}/{a.parent.name}/{a.stem}"


def iter_raw_sequence(
    annotation: str | os.PathLike,
    *,
    skip_bad: bool = False,
    stats: ReadStats | None = None,
    paths: RawSequencePaths | None = None,
) -> Iterator[Sample]:
    """Stream the annotated frames of one raw sequence (decoding its video as it goes)."""
    stats = stats if stats is not None else ReadStats()
    paths = paths or raw_paths_for_annotation(annotation)
    seq = read_sequence_proto(paths.annotation)
    seq_id = sequence_id_for(paths.annotation)
    category = category_from_path(paths.annotation) or (
        seq.objects[0].category if seq.objects else "unknown"
    )
    objects = objects_by_id(seq, str(paths.annotation))
    geometry: list[ar_pb2.ARFrame] | None = None
    video = VideoFrames(paths.video)
    try:
        for k, fa in enumerate(seq.frame_annotations):
            where = f"{paths.annotation}: frame annotation {k} (frame_id {fa.frame_id})"
            try:
                fallback = None
                if not (fa.HasField("camera") and len(fa.camera.intrinsics) == 9):
                    if geometry is None:
                        geometry = (
                            list(iter_geometry(paths.geometry)) if paths.geometry.is_file() else []
                        )
                    fallback = geometry[fa.frame_id].camera if fa.frame_id < len(geometry) else None
                image = video.frame(int(fa.frame_id))
                sample = decode_frame_annotation(
                    fa,
                    image,
                    objects=objects,
                    category=category,
                    sequence_id=seq_id,
                    where=where,
                    fallback_camera=fallback,
                    stats=stats,
                )
            except DataFormatError as err:
                if not str(err).startswith(str(paths.annotation)):
                    err = DataFormatError(f"{where}: {err}")
                if not skip_bad:
                    raise err from None
                stats.skip(err)
                continue
            stats.frames += 1
            yield sample
    finally:
        video.close()

"""Objectron's raw form: annotation ``Sequence`` + video + AR geometry stream.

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
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from google.protobuf.message import DecodeError

from catpose.data.errors import DataFormatError, ReadStats
from catpose.data.frame_codec import (
    _landscape_factor,
    camera_to_landscape_K,
    decode_object,
    encode_object_points,
    landscape_projection_matrix,
    resolve_camera,
)
from catpose.data.index import category_from_path
from catpose.data.proto import a_r_capture_metadata_pb2 as ar_pb2
from catpose.data.proto import annotation_data_pb2 as ann_pb2
from catpose.data.proto import object_pb2
from catpose.geometry.box import UNIT_KEYPOINTS
from catpose.geometry.camera import M_CV_TO_GL
from catpose.geometry.se3 import rigid_inverse, rigid_transform
from catpose.structures import Plane, Sample

log = logging.getLogger(__name__)

__all__ = [
    "RawSequencePaths",
    "iter_geometry",
    "iter_raw_sequence",
    "raw_paths_for_annotation",
    "read_sequence_proto",
    "write_raw_sequence",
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


# ============================================================================ writing
def _obj_T_cam_gl(obj) -> np.ndarray:
    """(4, 4) object → Objectron camera frame (rotation and translation, no scale)."""
    return rigid_transform(M_CV_TO_GL @ obj.rotation_cv, M_CV_TO_GL @ obj.translation_cv)


def _camera_poses(samples: Sequence[Sample]) -> list[np.ndarray]:
    """T_world_from_cam (Objectron camera frame → world) per frame.

    Samples that carry ``T_world_from_cam`` use it. Otherwise the world is the camera frame of
    frame 0 (identity) and later frames get the camera pose that keeps their first object
    static in the world (exact for static scenes, which Objectron's videos are).
    """
    poses: list[np.ndarray] = []
    anchors: dict[int, np.ndarray] = {}  # object_id -> T_world_from_obj
    for i, s in enumerate(samples):
        if s.T_world_from_cam is not None:
            T_wc = np.asarray(s.T_world_from_cam, dtype=np.float64).reshape(4, 4)
        elif i == 0:
            T_wc = np.eye(4)
        else:
            known = [o for o in s.objects if o.object_id in anchors]
            T_wc = (
                anchors[known[0].object_id] @ rigid_inverse(_obj_T_cam_gl(known[0])) if known else poses[-1]
            )
        for o in s.objects:
            anchors.setdefault(o.object_id, T_wc @ _obj_T_cam_gl(o))
        poses.append(T_wc)
    return poses


def _ar_camera(msg: ar_pb2.ARCamera, sample: Sample, T_wc: np.ndarray) -> None:
    cam = sample.camera
    K = camera_to_landscape_K(cam)
    msg.tracking_state = ar_pb2.ARCamera.NORMAL
    msg.tracking_state_reason = ar_pb2.ARCamera.NONE
    msg.transform.extend(T_wc.reshape(-1).tolist())
    msg.view_matrix.extend(rigid_inverse(T_wc).reshape(-1).tolist())
    msg.intrinsics.extend(K.reshape(-1).tolist())
    msg.projection_matrix.extend(landscape_projection_matrix(cam).reshape(-1).tolist())
    f = _landscape_factor(cam.width, cam.height)
    msg.image_resolution_width = int(round(cam.height * f))
    msg.image_resolution_height = int(round(cam.width * f))


def _objects_world(
    samples: Sequence[Sample], poses: list[np.ndarray], objects_world
) -> dict[int, tuple[str, np.ndarray, np.ndarray, np.ndarray, bool]]:
    """object_id -> (category, R_world, t_world, scale, mug)."""
    out: dict[int, tuple[str, np.ndarray, np.ndarray, np.ndarray, bool]] = {}
    for s, T_wc in zip(samples, poses, strict=True):
        for o in s.objects:
            if o.object_id not in out:
                T_wo = T_wc @ _obj_T_cam_gl(o)
                out[o.object_id] = (o.category, T_wo[:3, :3], T_wo[:3, 3], o.scale, o.mug)
    if objects_world is not None:
        items = (
            objects_world.items()
            if isinstance(objects_world, Mapping)
            else enumerate(objects_world)
        )
        for oid, (R, t, scale) in items:
            cat, mug = (out[oid][0], out[oid][4]) if oid in out else ("", False)
            out[int(oid)] = (
                cat,
                np.asarray(R, float).reshape(3, 3),
                np.asarray(t, float).reshape(3),
                np.asarray(scale, float).reshape(3),
                mug,
            )
    return out


def _write_video(path: Path, samples: Sequence[Sample], codec: str, fps: int) -> None:
    import av

    h, w = samples[0].image.shape[:2]
    tmp = path.with_name(path.name + ".tmp")
    with av.open(str(tmp), "w", format="mov") as container:
        if codec == "h264":
            stream = container.add_stream("libx264rgb", rate=fps)
            stream.pix_fmt = "rgb24"
            stream.options = {"qp": "0", "preset": "ultrafast"}  # lossless
        elif codec == "mjpeg":
            stream = container.add_stream("mjpeg", rate=fps)
            stream.pix_fmt = "yuvj444p"
            stream.options = {"q:v": "2"}
        else:
            stream = container.add_stream(codec, rate=fps)
        stream.width, stream.height = w, h
        for s in samples:
            if s.image.shape[:2] != (h, w):
                raise ValueError(
                    f"{path}: all frames of a video need one size, got {s.image.shape[:2]} and {(h, w)}"
                )
            frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(s.image), format="rgb24")
            for packet in stream.encode(frame):
                container.mux(packet)
        for packet in stream.encode():
            container.mux(packet)
    os.replace(tmp, path)


def write_raw_sequence(
    root: str | os.PathLike,
    category: str,
    batch: int | str,
    index: int | str,
    samples: Sequence[Sample],
    objects_world=None,
    *,
    codec: str = "h264",
    fps: int = 30,
) -> RawSequencePaths:
    """Write one video in Objectron's raw form under ``root``.

    Args:
        root: dataset root (gets ``annotations/`` and ``videos/``).
        category, batch, index: the sequence id ``{category}/batch-{batch}/{index}``.
        samples: the frames in video order (one size). Annotation ``frame_id`` = position.
        objects_world: optional world boxes per object id, ``{id: (R (3,3), t (3,), scale (3,))}``
            or a list indexed by id; by default each object's pose in the first frame it
            appears in, mapped to the world with that frame's camera pose.
        codec: ``"h264"`` (lossless libx264rgb, the default), ``"mjpeg"`` or any PyAV encoder.

    Camera poses: a Sample's ``T_world_from_cam`` when present; otherwise world = camera of
    frame 0 and later poses keep the first object static (see ``_camera_poses``).
    """
    if not samples:
        raise ValueError("write_raw_sequence: a sequence needs at least one frame")
    paths = raw_paths(root, category, batch, index)
    paths.annotation.parent.mkdir(parents=True, exist_ok=True)
    paths.video.parent.mkdir(parents=True, exist_ok=True)
    poses = _camera_poses(samples)
    world = _objects_world(samples, poses, objects_world)

    seq = ann_pb2.Sequence()
    for oid in sorted(world):
        cat, R, t, s, mug = world[oid]
        o = seq.objects.add()
        o.id = oid
        o.category = "mug" if mug else (cat or category)
        o.type = object_pb2.Object.BOUNDING_BOX
        o.method = object_pb2.Object.ANNOTATION
        o.rotation.extend(R.reshape(-1).tolist())
        o.translation.extend(t.tolist())
        o.scale.extend(s.tolist())
        for p in (UNIT_KEYPOINTS * s) @ R.T + t:
            kp = o.keypoints.add()
            kp.x, kp.y, kp.z = (float(v) for v in p)

    geometry = bytearray()
    for i, (sample, T_wc) in enumerate(zip(samples, poses, strict=True)):
        fa = seq.frame_annotations.add()
        fa.frame_id = i
        fa.timestamp = sample.timestamp_us / 1e6
        _ar_camera(fa.camera, sample, T_wc)
        if sample.plane is not None:
            fa.plane_center.extend(sample.plane.center_gl.tolist())
            fa.plane_normal.extend(sample.plane.normal_gl.tolist())
        for obj in sample.objects:
            oa = fa.annotations.add()
            oa.object_id = obj.object_id
            oa.visibility = obj.visibility
            p2, p3 = encode_object_points(obj, sample.camera)
            for j in range(9):
                kp = oa.keypoints.add()
                kp.id = j
                kp.point_3d.x, kp.point_3d.y, kp.point_3d.z = (float(v) for v in p3[j])
                kp.point_2d.x, kp.point_2d.y, kp.point_2d.depth = (float(v) for v in p2[j])
        ar = ar_pb2.ARFrame()
        ar.timestamp = fa.timestamp
        ar.camera.CopyFrom(fa.camera)
        if sample.plane is not None:
            anchor = ar.plane_anchor.add()
            anchor.identifier = "ground"
            anchor.alignment = ar_pb2.ARPlaneAnchor.HORIZONTAL
            c_w = T_wc[:3, :3] @ sample.plane.center_gl + T_wc[:3, 3]
            n_w = T_wc[:3, :3] @ sample.plane.normal_gl
            anchor.transform.extend(_plane_transform(c_w, n_w).reshape(-1).tolist())
        pts = ar.raw_feature_points
        for oid in sorted(world):
            _, R, t, s, _ = world[oid]
            for p in (UNIT_KEYPOINTS[1:] * s) @ R.T + t:
                q = pts.point.add()
                q.x, q.y, q.z = (float(v) for v in p)
        pts.count = len(pts.point)
        data = ar.SerializeToString(deterministic=True)
        geometry += struct.pack("<I", len(data)) + data

    _atomic_write(paths.annotation, seq.SerializeToString(deterministic=True))
    _atomic_write(paths.geometry, bytes(geometry))
    _write_video(paths.video, samples, codec, fps)
    return paths


def _plane_transform(center: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """(4, 4) anchor → world with the anchor's +y along ``normal`` (as ARKit's plane anchors)."""
    y = normal / np.linalg.norm(normal)
    a = np.array([1.0, 0.0, 0.0]) if abs(y[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    x = np.cross(y, a)
    x /= np.linalg.norm(x)
    z = np.cross(x, y)
    return rigid_transform(np.stack([x, y, z], axis=1), center)


def _atomic_write(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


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


def _objects_by_id(seq: ann_pb2.Sequence, where: str) -> dict[int, object_pb2.Object]:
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
    objects = _objects_by_id(seq, str(paths.annotation))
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

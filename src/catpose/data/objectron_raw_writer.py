"""Writing Objectron's raw form (the layout and conventions: :mod:`catpose.data.objectron_raw`).

:func:`write_raw_sequence` turns the frames of one sequence into ``annotations/.../j.pbdata``,
``videos/.../j/video.MOV`` and ``geometry.pbdata``, as Objectron lays them out, so that the raw
reader, converters and tests have real files to read.
"""

from __future__ import annotations

import logging
import os
import struct
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from catpose.data.frame_codec import (
    camera_to_landscape_K,
    encode_object_points,
    landscape_factor,
    landscape_projection_matrix,
)
from catpose.data.objectron_raw import RawSequencePaths, raw_paths
from catpose.data.proto import a_r_capture_metadata_pb2 as ar_pb2
from catpose.data.proto import annotation_data_pb2 as ann_pb2
from catpose.data.proto import object_pb2
from catpose.geometry.box import UNIT_KEYPOINTS
from catpose.geometry.camera import M_CV_TO_GL
from catpose.geometry.se3 import rigid_inverse, rigid_transform
from catpose.structures import Sample

log = logging.getLogger(__name__)

__all__ = ["write_raw_sequence"]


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
    f = landscape_factor(cam.width, cam.height)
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

"""Frame sources for tracking: videos, frame folders, Objectron data and ROS bags.

Every source yields :class:`Frame` objects in playback order: an RGB image, its intrinsics, the
sequence it belongs to, and (for annotated Objectron data) the ground-truth :class:`Sample`.

- **Video file** (``.mp4 .mov .avi .mkv .webm .m4v``, decoded with PyAV) and **frame folder**
  (images sorted by name): intrinsics given by the user (``fx, fy, cx, cy`` in pixels, optionally
  for another image size).
- **Objectron data** (a tf.train.Example shard, a SequenceExample shard, a raw annotation file or a
  folder of them; :func:`catpose.data.read.read_samples`): intrinsics and ground truth from the
  records. Frames are grouped by ``sequence_id`` and ordered by ``frame_id`` (so even shuffled
  ``records_shuffled`` shards play as videos).
- **ROS bag**: a ROS 1 ``.bag``, a ROS 2 bag folder (``metadata.yaml`` + ``.db3``/``.mcap``) or a
  bare ``.mcap`` file, read with the pure-Python ``rosbags`` library. Images come from a
  ``sensor_msgs/Image`` (rgb8, bgr8, rgba8, bgra8, mono8) or ``sensor_msgs/CompressedImage`` topic,
  intrinsics from a ``sensor_msgs/CameraInfo`` topic (the latest one received at or before each
  image, else the first one); topics are found automatically when there is exactly one of each.
  With ``world_frame`` (CLI ``--world-frame odom``), each frame's camera pose comes from the bag's
  TF (``tf2_msgs/TFMessage`` on ``/tf`` and ``/tf_static``; :mod:`catpose.tracking.tf_buffer`):
  the transform from the image header's ``frame_id`` (an optical frame, REP 103: x right, y down,
  z forward = OpenCV) to ``world_frame`` at the header's stamp, as :attr:`Frame.T_world_from_cam`.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from catpose.geometry.camera import M_CV_TO_GL, Camera
from catpose.structures import Sample
from catpose.tracking.tf_buffer import TfBuffer, TfError, strip_frame

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")
VIDEO_SUFFIXES = (".mp4", ".mov", ".avi", ".mkv", ".webm", ".m4v")
IMAGE_TYPES = ("sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage")
INFO_TYPE = "sensor_msgs/msg/CameraInfo"
#: TF message types as rosbags names them (ROS 2 / ROS 1 tf2, and ROS 1's older tf package)
TF_TYPES = ("tf2_msgs/msg/TFMessage", "tf/msg/tfMessage")
#: TF topics: (topic, static)
TF_TOPICS = (("/tf", False), ("/tf_static", True))


class SourceError(ValueError):
    """Unreadable or unsuitable input (the message names the file and the problem)."""


@dataclass(frozen=True, eq=False)
class Frame:
    """One frame to track.

    Attributes:
        sequence_id: the sequence (video) it belongs to; the tracker restarts when it changes.
        frame_id: index within the sequence.
        image: (H, W, 3) uint8 RGB.
        camera: OpenCV intrinsics in pixels of ``image``.
        sample: the annotated Objectron sample (ground truth), or None.
        timestamp_ns: capture time (bags: the message's bag time), or None.
        stamp_ns: bags: the image header's stamp in nanoseconds (None elsewhere).
        ros_frame_id: bags: the image header's ``frame_id`` (the camera's optical frame).
        T_world_from_cam: (4, 4) camera pose, camera frame = the **Objectron camera frame**
            (looking down -z; ``R_world_from_cv = R @ M_CV_TO_GL``,
            :func:`catpose.tracking.world.world_from_cv`), metres. Objectron data: the sample's
            (``camera/extrinsics``); bags read with ``world_frame``: from TF; None where unknown.
    """

    sequence_id: str
    frame_id: int
    image: np.ndarray
    camera: Camera
    sample: Sample | None = None
    timestamp_ns: int | None = None
    stamp_ns: int | None = None
    ros_frame_id: str | None = None
    T_world_from_cam: np.ndarray | None = None


@dataclass(frozen=True)
class Intrinsics:
    """User-given pinhole intrinsics (pixels) and the image size they refer to (None = each frame's)."""

    fx: float
    fy: float
    cx: float
    cy: float
    size: tuple[int, int] | None = None

    def camera_for(self, width: int, height: int) -> Camera:
        if self.size is None:
            return Camera(self.fx, self.fy, self.cx, self.cy, width, height)
        return Camera(self.fx, self.fy, self.cx, self.cy, *self.size).resized(width, height)


def source_kind(path: Path) -> str:
    """``"video"``, ``"folder"``, ``"rosbag"`` or ``"objectron"`` for an input path.

    Raises:
        FileNotFoundError: no such path.
    """
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such file or folder")
    if path.is_dir():
        if (path / "metadata.yaml").is_file():
            return "rosbag"
        if any(f.suffix.lower() in IMAGE_SUFFIXES for f in path.iterdir() if f.is_file()):
            return "folder"
        return "objectron"
    suffix = path.suffix.lower()
    if suffix in VIDEO_SUFFIXES:
        return "video"
    if suffix in (".bag", ".mcap", ".db3"):
        return "rosbag"
    if suffix in IMAGE_SUFFIXES:
        return "folder"
    return "objectron"


# ---------------------------------------------------------------------------- video / folder
def _read_image(path: Path) -> np.ndarray:
    import cv2

    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise SourceError(f"{path}: cannot read this image (corrupt or unsupported format)")
    return np.ascontiguousarray(img[:, :, ::-1])


def iter_video(path: Path, intrinsics: Intrinsics, max_frames: int = 0) -> Iterator[Frame]:
    """Frames of a video file (PyAV)."""
    import av

    try:
        container = av.open(str(path))
    except Exception as exc:  # PyAV raises several error types
        raise SourceError(f"{path}: cannot open this video ({type(exc).__name__}: {exc})") from None
    with container:
        if not container.streams.video:
            raise SourceError(f"{path}: no video stream")
        for i, frame in enumerate(container.decode(video=0)):
            if max_frames and i >= max_frames:
                return
            img = frame.to_ndarray(format="rgb24")
            yield Frame(path.stem, i, img, intrinsics.camera_for(img.shape[1], img.shape[0]))


def iter_folder(path: Path, intrinsics: Intrinsics, max_frames: int = 0) -> Iterator[Frame]:
    """Frames of a folder of images (sorted by file name), or of one image."""
    files = [path] if path.is_file() else sorted(f for f in path.iterdir() if f.suffix.lower() in IMAGE_SUFFIXES)
    if not files:
        raise SourceError(f"{path}: no images ({', '.join(IMAGE_SUFFIXES)}) in this folder")
    name = path.stem if path.is_file() else path.name
    for i, f in enumerate(files):
        if max_frames and i >= max_frames:
            return
        img = _read_image(f)
        yield Frame(name, i, img, intrinsics.camera_for(img.shape[1], img.shape[0]))


# ---------------------------------------------------------------------------- Objectron
def iter_objectron(path: Path, max_frames: int = 0, skip_bad: bool = False) -> Iterator[Frame]:
    """Frames of Objectron data, one sequence after the other, each ordered by ``frame_id``.

    Sequences are played in the order they first appear; ``max_frames`` limits each sequence.
    """
    from catpose.data.read import read_samples

    by_seq: dict[str, list[Sample]] = {}
    try:
        for s in read_samples(path, skip_bad=skip_bad):
            by_seq.setdefault(s.sequence_id, []).append(s)
    except FileNotFoundError:
        raise
    except ValueError as exc:
        raise SourceError(f"{path}: not readable as Objectron data ({exc})") from None
    if not by_seq:
        raise SourceError(
            f"{path}: no Objectron frames found (expected a video, a frame folder, a ROS bag, or "
            f"Objectron tf.record / raw annotation data)"
        )
    for seq, samples in by_seq.items():
        samples.sort(key=lambda s: s.frame_id)
        for k, s in enumerate(samples):
            if max_frames and k >= max_frames:
                break
            yield Frame(seq, int(s.frame_id), s.image, s.camera, s, int(s.timestamp_us * 1000),
                        T_world_from_cam=s.T_world_from_cam)


# ---------------------------------------------------------------------------- ROS bags
@dataclass(frozen=True)
class _Info:
    t: int
    camera: Camera


def _bag_reader(path: Path):
    """(reader, deserialize(raw, msgtype) or None for the reader's own) for any bag form."""
    from rosbags.typesys import Stores, get_typestore

    typestore = get_typestore(Stores.ROS2_HUMBLE)
    if path.suffix.lower() == ".mcap" and not (path.parent / "metadata.yaml").is_file():
        from rosbags.rosbag2.storage_mcap import McapReader

        return McapReader(path), lambda raw, t: typestore.deserialize_cdr(raw, t)
    from rosbags.highlevel import AnyReader

    bag = path.parent if path.suffix.lower() in (".mcap", ".db3") else path
    return AnyReader([bag], default_typestore=typestore), None


def _pick_topic(conns, types: tuple[str, ...], wanted: str | None, what: str, path: Path, flag: str) -> str:
    topics = {c.topic: c.msgtype for c in conns}
    if wanted is not None:
        if wanted not in topics:
            listing = ", ".join(f"{t} ({m})" for t, m in sorted(topics.items())) or "none"
            raise SourceError(f"{path}: {flag} {wanted!r} is not in this bag; its topics: {listing}")
        if topics[wanted] not in types:
            raise SourceError(f"{path}: topic {wanted!r} is {topics[wanted]}, expected {' or '.join(types)}")
        return wanted
    cands = sorted(t for t, m in topics.items() if m in types)
    if len(cands) != 1:
        listing = ", ".join(cands) if cands else "none"
        raise SourceError(
            f"{path}: cannot choose the {what} topic automatically ({len(cands)} of type "
            f"{' or '.join(types)}: {listing}); name it with {flag}"
        )
    return cands[0]


def _decode_image_msg(msg, msgtype: str, where: str) -> np.ndarray:
    import cv2

    if msgtype.endswith("CompressedImage"):
        img = cv2.imdecode(np.frombuffer(bytes(msg.data), np.uint8), cv2.IMREAD_COLOR)
        if img is None:
            raise SourceError(f"{where}: cannot decode the compressed image (format {msg.format!r})")
        return np.ascontiguousarray(img[:, :, ::-1])
    h, w, enc = int(msg.height), int(msg.width), str(msg.encoding).lower()
    channels = {"rgb8": 3, "bgr8": 3, "rgba8": 4, "bgra8": 4, "mono8": 1}
    if enc not in channels:
        raise SourceError(f"{where}: image encoding {enc!r} not supported; expected one of {list(channels)}")
    c = channels[enc]
    step = int(msg.step) or w * c
    data = np.frombuffer(bytes(msg.data), np.uint8)
    if data.size < h * step or step < w * c:
        raise SourceError(f"{where}: image data has {data.size} bytes, expected {h}x{step} for {w}x{h} {enc}")
    img = data[: h * step].reshape(h, step)[:, : w * c].reshape(h, w, c)
    if enc == "mono8":
        img = np.repeat(img, 3, axis=2)
    elif enc in ("bgr8", "bgra8"):
        img = img[:, :, 2::-1]
    else:
        img = img[:, :, :3]
    return np.ascontiguousarray(img)


def _header_of(msg, fallback_ns: int) -> tuple[int, str]:
    """(stamp in ns, frame_id) of a message's ``std_msgs/Header``; the bag time if it has none."""
    header = getattr(msg, "header", None)
    stamp = getattr(header, "stamp", None)
    if stamp is None:
        return fallback_ns, ""
    sec = getattr(stamp, "sec", getattr(stamp, "secs", 0))
    nsec = getattr(stamp, "nanosec", getattr(stamp, "nsecs", 0))
    return int(sec) * 1_000_000_000 + int(nsec), str(getattr(header, "frame_id", ""))


def _camera_from_info(msg, where: str) -> Camera:
    K = getattr(msg, "k", None)
    if K is None:
        K = getattr(msg, "K", None)
    K = np.asarray(K, dtype=np.float64).reshape(-1)
    w, h = int(msg.width), int(msg.height)
    if K.size != 9 or not np.isfinite(K).all() or K[0] <= 0 or K[4] <= 0 or w <= 0 or h <= 0:
        raise SourceError(f"{where}: CameraInfo has no valid K (got {K.tolist()}, {w}x{h})")
    return Camera(float(K[0]), float(K[4]), float(K[2]), float(K[5]), w, h)


def _open_bag(path: Path):
    """(an opened rosbags reader, its message deserializer); SourceError when it cannot be opened."""
    try:
        reader, deser = _bag_reader(path)
        reader.open()
    except Exception as exc:  # rosbags raises its own error types
        raise SourceError(f"{path}: cannot open this bag ({type(exc).__name__}: {exc})") from None
    return reader, deser or reader.deserialize


def _read_tf(conns, messages, deser, path: Path) -> TfBuffer:
    """The bag's ``/tf`` and ``/tf_static`` transforms; SourceError when it has neither."""
    static_of = dict(TF_TOPICS)
    tf_conns = [c for c in conns if c.topic in static_of and c.msgtype in TF_TYPES]
    if not tf_conns:
        listing = ", ".join(sorted(f"{c.topic} ({c.msgtype})" for c in conns)) or "none"
        raise SourceError(
            f"{path}: no TF in this bag (expected /tf or /tf_static of type {' or '.join(TF_TYPES)}), "
            f"so --world-frame gives no camera poses; its topics: {listing}"
        )
    buf = TfBuffer()
    for c, _, raw in messages(tf_conns):
        try:
            buf.add_message(deser(raw, c.msgtype), static_of[c.topic])
        except TfError as exc:
            raise SourceError(f"{path}:{c.topic}: {exc}") from None
    return buf


def read_bag_tf(path: Path) -> TfBuffer:
    """The TF transforms (``/tf``, ``/tf_static``) of a ROS 1 / ROS 2 bag or an MCAP file.

    Raises:
        SourceError: unreadable bag, no TF topic, or invalid transforms.
    """
    reader, deser = _open_bag(path)
    try:
        return _read_tf(list(reader.connections), reader.messages, deser, path)
    finally:
        reader.close()


def objectron_pose_from_optical(T_world_from_optical: np.ndarray) -> np.ndarray:
    """(4, 4) ``T_world_from_cam`` of the Objectron camera frame from the (4, 4) pose of an
    OpenCV / REP 103 optical frame (x right, y down, z forward): same origin, rotation
    ``R_world_from_cv @ M_CV_TO_GL`` (M_CV_TO_GL is its own inverse)."""
    T = np.array(T_world_from_optical, dtype=np.float64)
    T[:3, :3] = T[:3, :3] @ M_CV_TO_GL.T
    return T


def _camera_pose(tf: TfBuffer, world_frame: str, optical_frame: str, stamp_ns: int) -> np.ndarray | None:
    """``T_world_from_cam`` (Objectron camera frame) at ``stamp_ns``, or None where TF cannot say."""
    if not optical_frame or optical_frame not in tf:
        return None
    T = tf.lookup(world_frame, optical_frame, stamp_ns)
    return None if T is None else objectron_pose_from_optical(T)


def iter_rosbag(
    path: Path,
    image_topic: str | None = None,
    info_topic: str | None = None,
    intrinsics: Intrinsics | None = None,
    max_frames: int = 0,
    world_frame: str | None = None,
) -> Iterator[Frame]:
    """Frames of a ROS 1 / ROS 2 bag or an MCAP file (one sequence named after the file).

    With ``world_frame`` (a TF frame such as ``odom`` or ``map``), each frame gets
    ``T_world_from_cam`` from the bag's TF: the image header's ``frame_id`` (an optical frame) in
    ``world_frame`` at the header's stamp, converted to the Objectron camera frame; None where TF
    has no transform at that time or does not know the camera frame.

    Raises:
        SourceError: unreadable bag or topics; with ``world_frame``: a bag without TF, or a
            ``world_frame`` no transform mentions.
    """
    reader, deser = _open_bag(path)
    try:
        conns = list(reader.connections)
        messages = reader.messages
        img_topic = _pick_topic(conns, IMAGE_TYPES, image_topic, "image", path, "--image-topic")
        img_conns = [c for c in conns if c.topic == img_topic]
        infos: list[_Info] = []
        if intrinsics is None:
            cam_topic = _pick_topic(conns, (INFO_TYPE,), info_topic, "camera info", path, "--camera-info-topic")
            for c, t, raw in messages([x for x in conns if x.topic == cam_topic]):
                infos.append(_Info(int(t), _camera_from_info(deser(raw, c.msgtype), f"{path}:{cam_topic}")))
            if not infos:
                raise SourceError(f"{path}: no message on the camera info topic {cam_topic!r}")
        times = np.array([i.t for i in infos], dtype=np.int64)
        tf = None
        if world_frame is not None:
            world_frame = strip_frame(world_frame)
            tf = _read_tf(conns, messages, deser, path)
            if world_frame not in tf:
                raise SourceError(
                    f"{path}: --world-frame {world_frame!r} is not a frame of this bag's TF; the frames "
                    f"TF knows: {', '.join(tf.frames) or 'none'}"
                )
        for k, (c, t, raw) in enumerate(messages(img_conns)):
            if max_frames and k >= max_frames:
                return
            msg = deser(raw, c.msgtype)
            img = _decode_image_msg(msg, c.msgtype, f"{path}:{img_topic} message {k}")
            stamp_ns, ros_frame = _header_of(msg, int(t))
            h, w = img.shape[:2]
            if intrinsics is not None:
                cam = intrinsics.camera_for(w, h)
            else:
                j = max(int(np.searchsorted(times, int(t), side="right")) - 1, 0)
                cam = infos[j].camera
                if (cam.width, cam.height) != (w, h):
                    cam = cam.resized(w, h)
            T_wc = None if tf is None else _camera_pose(tf, world_frame, strip_frame(ros_frame), stamp_ns)
            yield Frame(path.stem, k, img, cam, None, int(t), stamp_ns, ros_frame, T_wc)
    finally:
        reader.close()


def iter_source(
    path: Path,
    intrinsics: Intrinsics | None = None,
    *,
    image_topic: str | None = None,
    info_topic: str | None = None,
    max_frames: int = 0,
    skip_bad: bool = False,
    world_frame: str | None = None,
) -> Iterator[Frame]:
    """Frames of any supported input (see the module docstring).

    ``world_frame``: bags only, the TF frame the camera poses are expressed in (see
    :func:`iter_rosbag`); a SourceError for any other input.
    """
    kind = source_kind(path)
    if world_frame is not None and kind != "rosbag":
        raise SourceError(f"{path}: world_frame (--world-frame) needs a ROS bag with TF; this is a {kind} input")
    if kind in ("video", "folder"):
        if intrinsics is None:
            raise SourceError(
                f"{path}: a {kind} needs --intrinsics fx,fy,cx,cy (pixels of its images); without them "
                f"no 3D pose can be computed"
            )
        return (iter_video if kind == "video" else iter_folder)(path, intrinsics, max_frames)
    if kind == "rosbag":
        return iter_rosbag(path, image_topic, info_topic, intrinsics, max_frames, world_frame)
    return iter_objectron(path, max_frames, skip_bad)

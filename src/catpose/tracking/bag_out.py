"""Poses back into a bag: a copy of the input ROS bag with the tracker's output as new topics.

:class:`BagPoseWriter` collects, per tracked image message, the tracked objects, then writes a
new bag of the input's family — a ROS 1 ``.bag`` for a ROS 1 input, a ROS 2 bag folder with the
input's storage (sqlite3 or MCAP) for a ROS 2 input — holding every message of the input,
unchanged, plus (``prefix`` defaults to ``/catpose``):

- ``<prefix>/poses`` — ``geometry_msgs/PoseArray``: each object's box centre and orientation;
- ``<prefix>/markers`` — ``visualization_msgs/MarkerArray``: a ``DELETEALL`` marker, then one
  ``LINE_LIST`` cuboid per object (``ns`` = category, ``id`` = track id, the track's colour,
  ``text`` = ``"#id category score"``), so RViz / Foxglove show the boxes over the camera;
- ROS 2 only: ``<prefix>/detections`` — ``vision_msgs/Detection3DArray`` (vision_msgs 4.x, the
  type Isaac ROS CenterPose publishes): per object ``id`` = track id, one hypothesis
  (``class_id`` = category, ``score``, pose), ``bbox`` centre pose and size.

Every output message carries the image's header (stamp and ``frame_id``) and is written at the
image's bag time. Poses are in the camera's optical frame, which is the OpenCV frame (x right,
y down, z forward) — ROS's ``*_optical_frame`` convention — and in the pose's units: metres when
a metric cue fixed the scale, else relative units (box height 1; ``ObjectPose.scale_source``).
The bag is written under a temporary name beside ``out`` and renamed when complete, so an
interrupted run leaves no half-written bag. A bare ``.mcap`` file (no ``metadata.yaml``) is read but cannot be copied: give
its bag folder.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from catpose.geometry.box import EDGES

#: vision_msgs 4.x (ROS 2 Humble and later) definitions, registered into the typestore.
VISION_MSGS = {
    "vision_msgs/msg/ObjectHypothesis": "string class_id\nfloat64 score\n",
    "vision_msgs/msg/ObjectHypothesisWithPose":
        "vision_msgs/ObjectHypothesis hypothesis\ngeometry_msgs/PoseWithCovariance pose\n",
    "vision_msgs/msg/BoundingBox3D": "geometry_msgs/Pose center\ngeometry_msgs/Vector3 size\n",
    "vision_msgs/msg/Detection3D":
        "std_msgs/Header header\nvision_msgs/ObjectHypothesisWithPose[] results\n"
        "vision_msgs/BoundingBox3D bbox\nstring id\n",
    "vision_msgs/msg/Detection3DArray": "std_msgs/Header header\nvision_msgs/Detection3D[] detections\n",
}

_NUMPY = {"bool": np.bool_, "int8": np.int8, "uint8": np.uint8, "byte": np.uint8, "char": np.uint8,
          "int16": np.int16, "uint16": np.uint16, "int32": np.int32, "uint32": np.uint32,
          "int64": np.int64, "uint64": np.uint64, "float32": np.float32, "float64": np.float64}


class BagOutError(ValueError):
    """The bag cannot be written (the message names the path and the reason)."""


def bag_family(source: Path) -> str:
    """``"ros1"`` for a ``.bag`` file, ``"ros2"`` for a ROS 2 bag folder (or a file inside one).

    Raises:
        BagOutError: for a bare ``.mcap`` / ``.db3`` file without the folder's ``metadata.yaml``.
    """
    if source.is_file() and source.suffix.lower() == ".bag":
        return "ros1"
    folder = source if source.is_dir() else source.parent
    if not (folder / "metadata.yaml").is_file():
        raise BagOutError(f"{source}: --bag-out copies ROS 1 .bag files and ROS 2 bag folders (with "
                          f"metadata.yaml); this bare file has no metadata.yaml beside it")
    return "ros2"


def check_bag_out(source: Path, out: Path) -> str:
    """Validate ``--bag-out`` before any work; returns the bag family (see :func:`bag_family`)."""
    family = bag_family(source)
    if out.exists():
        raise BagOutError(f"--bag-out {out}: already exists; give a new path (bags are never overwritten)")
    if family == "ros1" and out.suffix.lower() != ".bag":
        raise BagOutError(f"--bag-out {out}: the input is a ROS 1 bag, so the output is a ROS 1 bag file: "
                          f"give a path ending in .bag")
    if family == "ros2" and out.suffix:
        raise BagOutError(f"--bag-out {out}: the input is a ROS 2 bag, so the output is a bag folder: "
                          f"give a path without a suffix")
    if not out.parent.is_dir():
        raise BagOutError(f"--bag-out {out}: folder {out.parent} does not exist")
    return family


def ros2_typestore():
    """rosbags' ROS 2 Humble typestore with the :data:`VISION_MSGS` types registered."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    types = {}
    for name, text in VISION_MSGS.items():
        types.update(get_types_from_msg(text, name))
    store.register(types)
    return store


def default_message(store, msgtype: str, **given):
    """A message of ``msgtype`` with every field not in ``given`` zero / empty (any distro's fields)."""
    from rosbags.typesys.base import Nodetype

    def zero(node):
        kind, spec = node
        if kind == Nodetype.BASE:
            name = spec[0]
            return "" if name == "string" else False if name == "bool" else 0.0 if name.startswith("float") else 0
        if kind == Nodetype.NAME:
            return default_message(store, spec)
        sub, length = spec
        if sub[0] == Nodetype.BASE and sub[1][0] in _NUMPY:
            return np.zeros(length if kind == Nodetype.ARRAY else 0, dtype=_NUMPY[sub[1][0]])
        return [zero(sub) for _ in range(length)] if kind == Nodetype.ARRAY else []

    _, fields = store.fielddefs[msgtype]
    values = {name: given[name] if name in given else zero(node) for name, node in fields}
    unknown = set(given) - {name for name, _ in fields}
    if unknown:
        raise KeyError(f"{msgtype} has no field(s) {sorted(unknown)}")
    return store.types[msgtype](**values)


@dataclass(frozen=True)
class _Out:
    t: int
    stamp_ns: int
    frame_id: str
    objects: tuple  # of (track_id, ObjectPose)


class BagPoseWriter:
    """Collects tracked frames of a bag and writes the copy with pose topics on :meth:`close`.

    Args:
        source: the input bag (as given to ``catpose track``).
        out: the new bag (ROS 1: a ``.bag`` path; ROS 2: a folder path); must not exist.
        prefix: topic prefix of the output topics.
    """

    def __init__(self, source: Path, out: Path, prefix: str = "/catpose") -> None:
        if not prefix.startswith("/") or prefix.endswith("/") or len(prefix) < 2:
            raise BagOutError(f"--pose-topic {prefix!r}: expected a topic prefix like /catpose")
        self.source, self.out, self.prefix = Path(source), Path(out), prefix
        self.family = check_bag_out(self.source, self.out)
        self._items: list[_Out] = []

    def add(self, frame, tracked) -> None:
        """Record the tracked objects of one bag frame (a :class:`~catpose.tracking.sources.Frame`)."""
        if frame.timestamp_ns is None:
            raise BagOutError(f"{self.source}: frame {frame.frame_id} has no bag time; --bag-out needs a bag input")
        stamp = frame.stamp_ns if frame.stamp_ns is not None else frame.timestamp_ns
        self._items.append(_Out(int(frame.timestamp_ns), int(stamp), frame.ros_frame_id or "camera",
                                tuple((int(t.track_id), t.pose) for t in tracked)))

    # ------------------------------------------------------------------ writing
    def close(self) -> Path:
        """Write the bag (to a temporary name beside ``out``, renamed when complete); returns its path."""
        if self.family == "ros1":  # one file: the project's atomic writer
            from catpose.io import atomic_path

            with atomic_path(self.out) as tmp:
                tmp.unlink()  # rosbags' writer creates the file itself
                self._write_ros1(tmp)
            return self.out
        # a bag folder: written into a fresh temporary folder beside it, then renamed
        parent = Path(tempfile.mkdtemp(prefix=f".{self.out.name}.tmp", dir=self.out.parent))
        try:
            staged = parent / self.out.name  # rosbags names the storage file after the folder
            self._write_ros2(staged)
            os.replace(staged, self.out)
        finally:
            shutil.rmtree(parent, ignore_errors=True)
        return self.out

    def _write_ros1(self, tmp: Path) -> None:
        from rosbags.rosbag1 import Reader, Writer
        from rosbags.typesys import Stores, get_typestore

        store = get_typestore(Stores.ROS1_NOETIC)
        with Reader(self.source) as reader, Writer(tmp) as writer:
            conns = {}
            for c in reader.connections:
                ext = c.ext
                conns[c.id] = writer.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data, md5sum=c.digest,
                                                    callerid=getattr(ext, "callerid", None),
                                                    latching=getattr(ext, "latching", None))
            ours = self._add_ours(writer, store, ros2=False)
            self._merge(reader.messages(), conns, writer, store, ours, store.serialize_ros1, ros2=False)

    def _write_ros2(self, tmp: Path) -> None:
        from rosbags.rosbag2 import Reader, StoragePlugin, Writer

        store = ros2_typestore()
        folder = self.source if self.source.is_dir() else self.source.parent
        with Reader(folder) as reader:
            mcap = any(folder.glob("*.mcap"))
            plugin = StoragePlugin.MCAP if mcap else StoragePlugin.SQLITE3
            with Writer(tmp, version=9, storage_plugin=plugin) as writer:
                conns = {}
                for c in reader.connections:
                    ext = c.ext
                    conns[c.id] = writer.add_connection(
                        c.topic, c.msgtype, typestore=store if c.msgtype in store.types else None,
                        msgdef=None if c.msgtype in store.types else c.msgdef.data,
                        serialization_format=getattr(ext, "serialization_format", "cdr"),
                        offered_qos_profiles=getattr(ext, "offered_qos_profiles", ()) or ())
                ours = self._add_ours(writer, store, ros2=True)
                self._merge(reader.messages(), conns, writer, store, ours, store.serialize_cdr, ros2=True)

    def _add_ours(self, writer, store, ros2: bool) -> dict:
        topics = {"poses": "geometry_msgs/msg/PoseArray", "markers": "visualization_msgs/msg/MarkerArray"}
        if ros2:
            topics["detections"] = "vision_msgs/msg/Detection3DArray"
        return {key: (writer.add_connection(f"{self.prefix}/{key}", msgtype, typestore=store), msgtype)
                for key, msgtype in topics.items()}

    def _merge(self, messages, conns, writer, store, ours, serialize, ros2: bool) -> None:
        items = sorted(self._items, key=lambda o: o.t)
        k = 0
        for conn, t, raw in messages:
            writer.write(conns[conn.id], t, raw)
            while k < len(items) and items[k].t <= t:
                self._write_item(writer, store, ours, serialize, items[k], k, ros2)
                k += 1
        for j in range(k, len(items)):
            self._write_item(writer, store, ours, serialize, items[j], j, ros2)

    def _write_item(self, writer, store, ours, serialize, item: _Out, seq: int, ros2: bool) -> None:
        for key, msg in pose_messages(store, item, seq, ros2).items():
            conn, msgtype = ours[key]
            writer.write(conn, item.t, serialize(msg, msgtype))


def pose_messages(store, item: _Out, seq: int, ros2: bool) -> dict:
    """The output messages (``poses``, ``markers``, ROS 2 ``detections``) of one tracked frame."""
    from scipy.spatial.transform import Rotation

    from catpose.viz.overlay import track_color

    def make(msgtype, **kw):
        return default_message(store, msgtype, **kw)

    stamp = make("builtin_interfaces/msg/Time", sec=item.stamp_ns // 1_000_000_000,
                 nanosec=item.stamp_ns % 1_000_000_000)
    head = {"stamp": stamp, "frame_id": item.frame_id}
    if not ros2:
        head["seq"] = seq
    header = make("std_msgs/msg/Header", **head)

    poses, markers, dets = [], [make("visualization_msgs/msg/Marker", header=header, action=3)], []
    for track_id, pose in item.objects:
        t = np.asarray(pose.translation_cv, dtype=np.float64)
        q = Rotation.from_matrix(np.asarray(pose.rotation_cv, dtype=np.float64)).as_quat()  # x, y, z, w
        p = make("geometry_msgs/msg/Pose",
                 position=make("geometry_msgs/msg/Point", x=t[0], y=t[1], z=t[2]),
                 orientation=make("geometry_msgs/msg/Quaternion", x=q[0], y=q[1], z=q[2], w=q[3]))
        poses.append(p)
        kp = np.asarray(pose.keypoints_3d_cv, dtype=np.float64)
        points = [make("geometry_msgs/msg/Point", x=kp[i, 0], y=kp[i, 1], z=kp[i, 2]) for e in EDGES for i in e]
        r, g, b = (c / 255.0 for c in track_color(track_id))
        size = np.asarray(pose.scale, dtype=np.float64)
        markers.append(make(
            "visualization_msgs/msg/Marker", header=header, ns=pose.category, id=track_id, type=5, action=0,
            pose=make("geometry_msgs/msg/Pose", orientation=make("geometry_msgs/msg/Quaternion", w=1.0)),
            scale=make("geometry_msgs/msg/Vector3", x=0.02 * float(size.max())),
            color=make("std_msgs/msg/ColorRGBA", r=r, g=g, b=b, a=1.0), points=points,
            text=f"#{track_id} {pose.category} {pose.score:.2f}"))
        if ros2:
            hyp = make("vision_msgs/msg/ObjectHypothesisWithPose",
                       hypothesis=make("vision_msgs/msg/ObjectHypothesis", class_id=pose.category,
                                       score=float(pose.score)),
                       pose=make("geometry_msgs/msg/PoseWithCovariance", pose=p))
            dets.append(make("vision_msgs/msg/Detection3D", header=header, results=[hyp], id=str(track_id),
                             bbox=make("vision_msgs/msg/BoundingBox3D", center=p,
                                       size=make("geometry_msgs/msg/Vector3", x=size[0], y=size[1], z=size[2]))))
    out = {"poses": make("geometry_msgs/msg/PoseArray", header=header, poses=poses),
           "markers": make("visualization_msgs/msg/MarkerArray", markers=markers)}
    if ros2:
        out["detections"] = make("vision_msgs/msg/Detection3DArray", header=header, detections=dets)
    return out


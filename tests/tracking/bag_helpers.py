"""Write small ROS 1 / ROS 2 bags with rosbags (images + CameraInfo, optionally TF) for the tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def write_bag(path: Path, images, K, kind: str = "ros1", encoding: str = "rgb8",
              image_topic: str = "/camera/image_raw", info_topic: str = "/camera/camera_info",
              extra_image_topic: str | None = None, frame_id: str = "camera",
              tf=(), tf_static=(), tf_type: str = "tf2_msgs/msg/TFMessage") -> Path:
    """Write ``images`` ((H, W, 3) uint8 RGB) at 30 Hz (stamps :func:`image_stamp_ns`) and one
    CameraInfo per image, headers with ``frame_id``.

    kind: ``"ros1"`` (a .bag file), ``"ros2"`` (a bag folder, sqlite3) or ``"mcap"`` (a bag
    folder with MCAP storage; its .mcap file also reads alone).
    tf: ``(stamp_ns, parent, child, T_parent_from_child (4, 4))`` per ``/tf`` message (one
    transform each, written at bag time ``stamp_ns``); tf_static: ``(parent, child, T)`` all in
    one ``/tf_static`` message; tf_type: their message type (ROS 1 also ``"tf/msg/tfMessage"``).
    """
    from rosbags.typesys import Stores, get_typestore

    if kind == "ros1":
        from rosbags.rosbag1 import Writer

        store = get_typestore(Stores.ROS1_NOETIC)
        writer = Writer(path)
        ser = store.serialize_ros1
    else:
        from rosbags.rosbag2 import StoragePlugin, Writer

        store = get_typestore(Stores.ROS2_HUMBLE)
        plugin = StoragePlugin.MCAP if kind == "mcap" else StoragePlugin.SQLITE3
        writer = Writer(path, version=9, storage_plugin=plugin)
        ser = store.serialize_cdr
    Image = store.types["sensor_msgs/msg/Image"]
    Info = store.types["sensor_msgs/msg/CameraInfo"]
    if tf or tf_static:
        _register_tf(store, tf_type)
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    ROI = store.types["sensor_msgs/msg/RegionOfInterest"]
    with writer:
        if tf or tf_static:
            _write_tf(writer, store, ser, kind, tf_type, tf, tf_static)
        c_img = writer.add_connection(image_topic, Image.__msgtype__, typestore=store)
        c_info = writer.add_connection(info_topic, Info.__msgtype__, typestore=store)
        c_extra = (writer.add_connection(extra_image_topic, Image.__msgtype__, typestore=store)
                   if extra_image_topic else None)
        for i, img in enumerate(images):
            t_ns = image_stamp_ns(i)
            stamp = Time(sec=t_ns // 10**9, nanosec=t_ns % 10**9)
            h, w = img.shape[:2]
            header = (Header(seq=i, stamp=stamp, frame_id=frame_id) if kind == "ros1"
                      else Header(stamp=stamp, frame_id=frame_id))
            data = img if encoding == "rgb8" else img[:, :, ::-1]
            msg = Image(header=header, height=h, width=w, encoding=encoding, is_bigendian=0,
                        step=w * 3, data=np.ascontiguousarray(data).reshape(-1))
            k = np.asarray(K, dtype=np.float64).reshape(9)
            roi = ROI(x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)
            fields = dict(header=header, height=h, width=w, distortion_model="plumb_bob",
                          binning_x=0, binning_y=0, roi=roi)
            if kind == "ros1":
                info = Info(D=np.zeros(5), K=k, R=np.eye(3).reshape(9), P=np.zeros(12), **fields)
            else:
                info = Info(d=np.zeros(5), k=k, r=np.eye(3).reshape(9), p=np.zeros(12), **fields)
            writer.write(c_info, t_ns, ser(info, Info.__msgtype__))
            writer.write(c_img, t_ns, ser(msg, Image.__msgtype__))
            if c_extra is not None:
                writer.write(c_extra, t_ns, ser(msg, Image.__msgtype__))
    return path


def image_stamp_ns(i: int) -> int:
    """Header stamp (and bag time) in ns of image ``i`` of :func:`write_bag`."""
    return 1_000_000_000 + i * 33_333_333


def quat_xyzw(R: np.ndarray) -> np.ndarray:
    """(4,) unit quaternion (x, y, z, w) of a (3, 3) rotation (scipy's order)."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(np.asarray(R, dtype=np.float64)).as_quat()


def _register_tf(store, tf_type: str) -> None:
    """Add the TF message type to a ROS 1 typestore (Noetic's has none; ROS 2 stores have tf2's)."""
    if tf_type in store.types:
        return
    from rosbags.typesys import get_types_from_msg

    store.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", tf_type))


def _write_tf(writer, store, ser, kind: str, tf_type: str, tf, tf_static) -> None:
    TF = store.types[tf_type]
    TS = store.types["geometry_msgs/msg/TransformStamped"]
    Tr = store.types["geometry_msgs/msg/Transform"]
    V = store.types["geometry_msgs/msg/Vector3"]
    Q = store.types["geometry_msgs/msg/Quaternion"]
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]

    def stamped(stamp_ns: int, parent: str, child: str, T) -> object:
        T = np.asarray(T, dtype=np.float64)
        x, y, z, w = quat_xyzw(T[:3, :3])
        stamp = Time(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9)
        header = Header(seq=0, stamp=stamp, frame_id=parent) if kind == "ros1" else Header(stamp=stamp, frame_id=parent)
        return TS(header=header, child_frame_id=child,
                  transform=Tr(translation=V(x=T[0, 3], y=T[1, 3], z=T[2, 3]), rotation=Q(x=x, y=y, z=z, w=w)))

    if tf_static:
        c = writer.add_connection("/tf_static", tf_type, typestore=store)
        msg = TF(transforms=[stamped(image_stamp_ns(0), p, ch, T) for p, ch, T in tf_static])
        writer.write(c, image_stamp_ns(0), ser(msg, tf_type))
    if tf:
        c = writer.add_connection("/tf", tf_type, typestore=store)
        for stamp_ns, p, ch, T in tf:
            writer.write(c, int(stamp_ns), ser(TF(transforms=[stamped(int(stamp_ns), p, ch, T)]), tf_type))

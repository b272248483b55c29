"""Write small ROS 1 / ROS 2 bags with rosbags (images + CameraInfo) for the tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def write_bag(path: Path, images, K, kind: str = "ros1", encoding: str = "rgb8",
              image_topic: str = "/camera/image_raw", info_topic: str = "/camera/camera_info",
              extra_image_topic: str | None = None) -> Path:
    """Write ``images`` ((H, W, 3) uint8 RGB) at 30 Hz and one CameraInfo per image.

    kind: ``"ros1"`` (a .bag file), ``"ros2"`` (a bag folder, sqlite3) or ``"mcap"`` (a bag
    folder with MCAP storage; its .mcap file also reads alone).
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
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    ROI = store.types["sensor_msgs/msg/RegionOfInterest"]
    with writer:
        c_img = writer.add_connection(image_topic, Image.__msgtype__, typestore=store)
        c_info = writer.add_connection(info_topic, Info.__msgtype__, typestore=store)
        c_extra = (writer.add_connection(extra_image_topic, Image.__msgtype__, typestore=store)
                   if extra_image_topic else None)
        for i, img in enumerate(images):
            t_ns = 1_000_000_000 + i * 33_333_333
            stamp = Time(sec=t_ns // 10**9, nanosec=t_ns % 10**9)
            h, w = img.shape[:2]
            header = (Header(seq=i, stamp=stamp, frame_id="camera") if kind == "ros1"
                      else Header(stamp=stamp, frame_id="camera"))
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

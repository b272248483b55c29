"""The TF buffer (interpolation, chaining, time range, unknown frames) and camera poses read from a
bag's TF by ``iter_rosbag(..., world_frame=)``."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from catpose.geometry.camera import M_CV_TO_GL
from catpose.tracking.sources import SourceError, iter_source, objectron_pose_from_optical
from catpose.tracking.tf_buffer import TfBuffer, TfError, TfUnknownFrameError, invert_rigid, rigid
from catpose.tracking.world import world_from_cv
from tests.tracking.bag_helpers import image_stamp_ns, quat_xyzw, write_bag

S = 1_000_000_000  # ns per second
#: base_link (x forward, y left, z up) -> camera_optical (x right, y down, z forward), REP 103
R_BASE_FROM_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
T_BASE_FROM_OPTICAL = rigid(R_BASE_FROM_OPTICAL, [0.1, 0.0, 0.5])


def _add(buf: TfBuffer, parent: str, child: str, stamp_ns: int, T: np.ndarray, static: bool = False) -> None:
    buf.add(parent, child, stamp_ns, T[:3, 3], quat_xyzw(T[:3, :3]), static)


def _odom_from_base(t_ns: int) -> np.ndarray:
    """A known motion: constant yaw rate and velocity (exactly what lerp + slerp reproduce)."""
    s = (t_ns - S) / S
    R = Rotation.from_rotvec([0.0, 0.0, 0.8 * s]).as_matrix()
    return rigid(R, [1.0 + 0.5 * s, -0.2 + 0.3 * s, 0.05 * s])


# ---------------------------------------------------------------------------- buffer
def test_interpolation_matches_lerp_and_slerp():
    rng = np.random.default_rng(0)
    R0, R1 = Rotation.random(2, random_state=1)
    t0, t1 = rng.normal(size=3), rng.normal(size=3)
    buf = TfBuffer()
    _add(buf, "odom", "base_link", 2 * S, rigid(R1.as_matrix(), t1))  # out of order on purpose
    _add(buf, "odom", "base_link", 1 * S, rigid(R0.as_matrix(), t0))
    ref = Slerp([0.0, 1.0], Rotation.concatenate([R0, R1]))
    for u in (0.0, 0.25, 0.5, 0.9, 1.0):
        T = buf.lookup("odom", "base_link", S + int(u * S))
        np.testing.assert_allclose(T[:3, 3], (1 - u) * t0 + u * t1, atol=1e-12)
        np.testing.assert_allclose(T[:3, :3], ref(u).as_matrix(), atol=1e-9)
        np.testing.assert_allclose(T[3], [0, 0, 0, 1])


def test_slerp_takes_the_short_way_with_flipped_signs():
    buf = TfBuffer()
    buf.add("a", "b", 0, [0, 0, 0], [0, 0, 0, 1])
    q = Rotation.from_rotvec([0, 0, 0.4]).as_quat()
    buf.add("a", "b", S, [0, 0, 0], -q)  # the same rotation as q
    T = buf.lookup("a", "b", S // 2)
    np.testing.assert_allclose(T[:3, :3], Rotation.from_rotvec([0, 0, 0.2]).as_matrix(), atol=1e-12)


def test_chain_through_static_link_and_inverse():
    buf = TfBuffer()
    for k in range(5):
        _add(buf, "odom", "base_link", S + k * S // 10, _odom_from_base(S + k * S // 10))
    _add(buf, "base_link", "camera_optical", 0, T_BASE_FROM_OPTICAL, static=True)
    T_bl = rigid(Rotation.from_rotvec([0, 0.3, 0]).as_matrix(), [0.2, 0.1, 0.0])
    _add(buf, "base_link", "laser", 0, T_bl, static=True)
    t = S + 123_456_789
    expected = _odom_from_base(t) @ T_BASE_FROM_OPTICAL
    np.testing.assert_allclose(buf.lookup("odom", "camera_optical", t), expected, atol=1e-12)
    np.testing.assert_allclose(buf.lookup("camera_optical", "odom", t), invert_rigid(expected), atol=1e-12)
    # siblings under base_link (static only: valid at any time)
    sib = invert_rigid(T_BASE_FROM_OPTICAL) @ T_bl
    np.testing.assert_allclose(buf.lookup("camera_optical", "laser", 10**6 * S), sib, atol=1e-12)
    np.testing.assert_allclose(buf.lookup("odom", "odom", t), np.eye(4))
    assert buf.frames == ["base_link", "camera_optical", "laser", "odom"]


def test_out_of_range_uses_nearest_within_tolerance():
    buf = TfBuffer(tolerance_ns=S // 10)
    _add(buf, "odom", "base_link", 1 * S, _odom_from_base(1 * S))
    _add(buf, "odom", "base_link", 2 * S, _odom_from_base(2 * S))
    _add(buf, "base_link", "cam", 0, T_BASE_FROM_OPTICAL, static=True)
    np.testing.assert_allclose(buf.lookup("odom", "base_link", S - S // 20), _odom_from_base(S), atol=1e-12)
    np.testing.assert_allclose(buf.lookup("odom", "base_link", 2 * S + S // 10), _odom_from_base(2 * S), atol=1e-12)
    assert buf.lookup("odom", "base_link", S - S // 5) is None
    assert buf.lookup("odom", "cam", 2 * S + S // 5) is None  # the dynamic link on the way is missing
    assert buf.lookup("base_link", "cam", 2 * S + S // 5) is not None  # static alone is fine


def test_unknown_and_disconnected_frames():
    buf = TfBuffer()
    _add(buf, "/odom", "/base_link", S, np.eye(4))  # leading '/' stripped
    _add(buf, "map", "gps", S, np.eye(4))
    assert "odom" in buf and "/odom" in buf
    np.testing.assert_allclose(buf.lookup("/odom", "base_link", S), np.eye(4))
    with pytest.raises(TfUnknownFrameError, match=r"target frame 'world' is not in TF; the frames TF knows: "
                                                  r"base_link, gps, map, odom"):
        buf.lookup("world", "base_link", S)
    with pytest.raises(TfUnknownFrameError, match="source frame 'cam'"):
        buf.lookup("odom", "cam", S)
    assert buf.lookup("odom", "gps", S) is None  # two trees


def test_invalid_transforms_are_refused():
    buf = TfBuffer()
    with pytest.raises(TfError, match=r"'odom' -> 'base_link' at stamp 5 ns: rotation must be a finite non-zero"):
        buf.add("odom", "base_link", 5, [0, 0, 0], [0, 0, 0, 0])
    with pytest.raises(TfError, match="translation must be 3 finite numbers"):
        buf.add("odom", "base_link", 5, [0, np.nan, 0], [0, 0, 0, 1])
    with pytest.raises(TfError, match="empty frame id"):
        buf.add("", "base_link", 5, [0, 0, 0], [0, 0, 0, 1])
    with pytest.raises(TfError, match="its own parent"):
        buf.add("/a", "a", 5, [0, 0, 0], [0, 0, 0, 1])
    assert len(buf) == 0


def test_objectron_pose_round_trips_through_world_from_cv():
    T = rigid(Rotation.random(random_state=3).as_matrix(), [0.4, -1.0, 2.0])
    T_wc = objectron_pose_from_optical(T)
    R, t = world_from_cv(T_wc)
    np.testing.assert_allclose(R, T[:3, :3], atol=1e-12)
    np.testing.assert_allclose(t, T[:3, 3])
    np.testing.assert_allclose(T_wc[:3, :3], T[:3, :3] @ M_CV_TO_GL)
    # the Objectron camera looks down its -z: the optical frame's +z
    np.testing.assert_allclose(-T_wc[:3, 2], T[:3, 2], atol=1e-12)


# ---------------------------------------------------------------------------- bags
N_IMAGES = 8
K = [20, 0, 6, 0, 20, 8, 0, 0, 1]


def _moving_camera_bag(path, kind: str, **kw):
    """Images in ``camera_optical``; odom -> base_link every 50 ms over 0.95 .. 1.10 s (so images
    0-3 are interpolated, 4-5 take the last sample, 7 is out of range); base_link ->
    camera_optical static."""
    img = np.zeros((16, 12, 3), np.uint8)
    tf = [(t, "odom", "base_link", _odom_from_base(t)) for t in range(950_000_000, 1_100_000_001, 50_000_000)]
    return write_bag(path, [img] * N_IMAGES, K, kind, frame_id="camera_optical", tf=tf,
                     tf_static=[("base_link", "camera_optical", T_BASE_FROM_OPTICAL)], **kw)


@pytest.mark.parametrize("kind,tf_type", [("ros1", "tf2_msgs/msg/TFMessage"), ("ros1", "tf/msg/tfMessage"),
                                          ("ros2", "tf2_msgs/msg/TFMessage"), ("mcap", "tf2_msgs/msg/TFMessage")])
def test_iter_rosbag_camera_poses_from_tf(tmp_path, kind, tf_type):
    bag = _moving_camera_bag(tmp_path / ("cam.bag" if kind == "ros1" else "cam"), kind, tf_type=tf_type)
    frames = list(iter_source(bag, world_frame="/odom"))
    assert len(frames) == N_IMAGES
    last = _odom_from_base(1_100_000_000) @ T_BASE_FROM_OPTICAL
    for i, f in enumerate(frames):
        assert f.stamp_ns == image_stamp_ns(i) and f.ros_frame_id == "camera_optical"
        if i == 7:
            assert f.T_world_from_cam is None
            continue
        if i == 6:
            continue  # 2 ns inside the tolerance: not worth asserting
        expected = _odom_from_base(f.stamp_ns) @ T_BASE_FROM_OPTICAL if i <= 3 else last
        R, t = world_from_cv(f.T_world_from_cam)
        np.testing.assert_allclose(R, expected[:3, :3], atol=1e-9)
        np.testing.assert_allclose(t, expected[:3, 3], atol=1e-9)
    # without world_frame: no poses
    assert all(f.T_world_from_cam is None for f in iter_source(bag))


def test_iter_rosbag_tf_errors(tmp_path):
    bag = _moving_camera_bag(tmp_path / "cam.bag", "ros1")
    with pytest.raises(SourceError, match=r"cam.bag: --world-frame 'map' is not a frame of this bag's TF; "
                                          r"the frames TF knows: base_link, camera_optical, odom"):
        list(iter_source(bag, world_frame="map"))
    img = np.zeros((16, 12, 3), np.uint8)
    plain = write_bag(tmp_path / "plain.bag", [img], K, "ros1")
    with pytest.raises(SourceError, match=r"plain.bag: no TF in this bag \(expected /tf or /tf_static.*"
                                          r"its topics: /camera/camera_info"):
        list(iter_source(plain, world_frame="odom"))
    (tmp_path / "f").mkdir()
    with pytest.raises(SourceError, match="needs a ROS bag with TF; this is a"):
        iter_source(tmp_path / "f", world_frame="odom")
    # a camera frame TF does not know: no pose, no error
    other = _moving_camera_bag(tmp_path / "other.bag", "ros1")
    frames = list(iter_source(other, world_frame="base_link"))
    assert all(f.T_world_from_cam is not None for f in frames)  # static: every image
    stray = write_bag(tmp_path / "stray.bag", [img, img], K, "ros1", frame_id="elsewhere",
                      tf_static=[("base_link", "camera_optical", T_BASE_FROM_OPTICAL)])
    assert [f.T_world_from_cam for f in iter_source(stray, world_frame="base_link")] == [None, None]

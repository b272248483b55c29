"""``catpose track`` end to end with the bundled model: a generated video (Objectron sequence
shards from the synthetic generator), the same frames as a folder / MP4, and ROS bags the test
writes; plus the temporal metrics on its output."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import torchvision  # noqa: F401  (import before the EGL renderer starts; the reverse order crashes)

from catpose.cli import main
from catpose.evaluation.temporal import temporal_metrics_from_files
from catpose.geometry.camera import gl_to_cv
from catpose.tracking.sources import SourceError, iter_source
from tests.tracking.bag_helpers import write_bag

WEIGHTS = Path(__file__).resolve().parents[2] / "src/catpose/assets/weights/cpu_cup_mug_shoe/best.pt"
FRAMES = 6


@pytest.fixture(scope="module")
def video(tmp_path_factory):
    """A generated 6-frame cup video (test split: instances the bundled model never saw)."""
    from catpose.data.synth import SynthConfig, generate_dataset
    from catpose.data.synth.render import RendererUnavailableError, get_renderer

    try:
        get_renderer()
    except RendererUnavailableError as exc:  # pragma: no cover - EGL is part of the environment
        pytest.skip(str(exc))
    out = tmp_path_factory.mktemp("trk")
    cfg = SynthConfig(categories=("cup",), videos=1, frames=FRAMES, size=(120, 160), seed=5,
                      split_fractions=(0.0, 0.0, 1.0), sequences=True, max_distractors=0,
                      occluder_prob=0.0, videos_per_shard=1)
    generate_dataset(cfg, out, workers=1, progress=False)
    frames = list(iter_source(out / "sequences"))
    assert len(frames) == FRAMES
    return out, frames


def _lines(path: Path) -> list[dict]:
    return [json.loads(s) for s in path.read_text().splitlines() if s.strip()]


def test_track_objectron_sequence(video, tmp_path, capsys):
    data, frames = video
    out = tmp_path / "out"
    rc = main(["track", str(data / "sequences"), "--weights", str(WEIGHTS), "--out", str(out), "--no-progress"])
    assert rc == 0
    preds = _lines(out / "predictions.jsonl")
    gts = _lines(out / "ground_truth.jsonl")
    assert [p["frame_id"] for p in preds] == list(range(FRAMES)) == [g["frame_id"] for g in gts]
    objs = [o for p in preds for o in p["objects"]]
    assert objs and all(isinstance(o["track_id"], int) for o in objs)
    assert all(o["object_id"] == 0 for g in gts for o in g["objects"])
    # the bundled model finds the cup and keeps one id through the 6 frames
    assert len({o["track_id"] for o in objs}) == 1
    assert sum(len(p["objects"]) for p in preds) >= FRAMES - 1
    # the evaluator reads the file (track_id is an extra key it ignores) ...
    assert main(["eval", "--gt", str(out / "ground_truth.jsonl"), "--pred", str(out / "predictions.jsonl"),
                 "--out", str(tmp_path / "ev")]) == 0
    # ... and so do the temporal metrics
    t = temporal_metrics_from_files(out / "ground_truth.jsonl", out / "predictions.jsonl")
    assert t.frames == FRAMES and t.id_switches == 0 and t.steps >= 1
    import av

    with av.open(str(out / "tracks.mp4")) as c:
        n = sum(1 for _ in c.decode(video=0))
    assert n == FRAMES
    assert "tracks" in capsys.readouterr().out


def test_track_folder_video_and_bags_agree(video, tmp_path):
    import cv2

    _, frames = video
    cam = frames[0].camera
    K = [cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1]
    folder = tmp_path / "frames"
    folder.mkdir()
    for f in frames:
        cv2.imwrite(str(folder / f"{f.frame_id:04d}.png"), f.image[:, :, ::-1])
    images = [f.image for f in frames]
    ros1 = write_bag(tmp_path / "cam.bag", images, K, "ros1")
    ros2 = write_bag(tmp_path / "cam_ros2", images, K, "ros2", encoding="bgr8")
    mcap_dir = write_bag(tmp_path / "cam_mcap", images, K, "mcap")
    bare = tmp_path / "bare.mcap"
    shutil.copy(next(mcap_dir.glob("*.mcap")), bare)
    intr = f"{cam.fx},{cam.fy},{cam.cx},{cam.cy}"
    results = {}
    for name, src, extra in [("folder", folder, ["--intrinsics", intr]), ("ros1", ros1, []),
                             ("ros2", ros2, []), ("mcap", bare, [])]:
        out = tmp_path / f"out_{name}"
        assert main(["track", str(src), "--weights", str(WEIGHTS), "--out", str(out), "--no-progress",
                     "--no-video", *extra]) == 0
        results[name] = _lines(out / "predictions.jsonl")
        assert len(results[name]) == FRAMES
        assert not (out / "ground_truth.jsonl").exists()
    # lossless inputs with the same intrinsics give the same tracks
    for name in ("ros1", "ros2", "mcap"):
        for a, b in zip(results["folder"], results[name], strict=True):
            assert len(a["objects"]) == len(b["objects"])
            for oa, ob in zip(a["objects"], b["objects"], strict=True):
                assert oa["track_id"] == ob["track_id"]
                np.testing.assert_allclose(oa["keypoints_2d"], ob["keypoints_2d"], atol=1e-3)


def test_bag_topic_errors(tmp_path):
    img = np.zeros((16, 12, 3), np.uint8)
    bag = write_bag(tmp_path / "two.bag", [img, img], [20, 0, 6, 0, 20, 8, 0, 0, 1], "ros1",
                    extra_image_topic="/other/image")
    with pytest.raises(SourceError, match="cannot choose the image topic automatically.*--image-topic"):
        list(iter_source(bag))
    with pytest.raises(SourceError, match="'/nope' is not in this bag; its topics: /camera/camera_info"):
        list(iter_source(bag, image_topic="/nope"))
    with pytest.raises(SourceError, match="is sensor_msgs/msg/CameraInfo, expected"):
        list(iter_source(bag, image_topic="/camera/camera_info"))
    frames = list(iter_source(bag, image_topic="/other/image"))
    assert len(frames) == 2 and frames[0].camera.fx == 20 and frames[0].timestamp_ns == 1_000_000_000


def test_cli_errors(tmp_path, capsys):
    folder = tmp_path / "f"
    folder.mkdir()
    import cv2

    cv2.imwrite(str(folder / "a.png"), np.zeros((8, 8, 3), np.uint8))
    assert main(["track", str(folder), "--weights", str(WEIGHTS), "--out", str(tmp_path / "o")]) == 2
    assert "--intrinsics fx,fy,cx,cy is required" in capsys.readouterr().err
    assert main(["track", str(tmp_path / "missing.mp4"), "--weights", str(WEIGHTS), "--out", str(tmp_path / "o")]) == 2
    assert "no such file or folder" in capsys.readouterr().err
    bad = tmp_path / "bad.bag"
    bad.write_bytes(b"not a bag")
    assert main(["track", str(bad), "--weights", str(WEIGHTS), "--out", str(tmp_path / "o")]) == 2
    assert "bad.bag: cannot open this bag" in capsys.readouterr().err
    junk = tmp_path / "junk.bin"
    junk.write_bytes(b"\x00" * 64)
    assert main(["track", str(junk), "--weights", str(WEIGHTS), "--out", str(tmp_path / "o")]) == 2
    assert "junk.bin" in capsys.readouterr().err
    assert main(["track", str(folder), "--weights", str(WEIGHTS), "--out", str(tmp_path / "o"),
                 "--intrinsics", "8,8,4,4", "--upright-hold", "0"]) == 2
    assert "--upright-hold: expected an integer >= 1, got 0" in capsys.readouterr().err


def test_rerun_recording(video, tmp_path):
    pytest.importorskip("rerun")
    data, _ = video
    out = tmp_path / "rr"
    assert main(["track", str(data / "sequences"), "--weights", str(WEIGHTS), "--out", str(out),
                 "--no-progress", "--no-video", "--rerun", "--max-frames", "3"]) == 0
    rrd = out / "tracks.rrd"
    assert rrd.is_file() and rrd.stat().st_size > 1000
    assert rrd.read_bytes()[:4] == b"RRF2"


def _bag_messages(path: Path) -> dict[str, list]:
    """topic -> [(bag time, message, raw bytes)] of any bag (rosbags' AnyReader)."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    from catpose.tracking.bag_out import VISION_MSGS

    store = get_typestore(Stores.ROS2_HUMBLE)
    out: dict[str, list] = {}
    with AnyReader([path], default_typestore=store) as reader:
        for c, t, raw in reader.messages():
            msg = None if c.msgtype in VISION_MSGS else reader.deserialize(raw, c.msgtype)
            out.setdefault(c.topic, []).append((t, msg, bytes(raw), c.msgtype))
    return out


@pytest.mark.parametrize("kind", ["ros1", "ros2", "mcap"])
def test_bag_out_writes_poses_back(video, tmp_path, kind):
    _, frames = video
    cam = frames[0].camera
    K = [cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1]
    src = write_bag(tmp_path / ("cam.bag" if kind == "ros1" else "cam"), [f.image for f in frames], K, kind)
    bag_out = tmp_path / ("poses.bag" if kind == "ros1" else "poses")
    out = tmp_path / "out"
    assert main(["track", str(src), "--weights", str(WEIGHTS), "--out", str(out), "--no-progress", "--no-video",
                 "--bag-out", str(bag_out)]) == 0
    preds = _lines(out / "predictions.jsonl")
    assert bag_out.exists() and not bag_out.with_name(bag_out.name + ".tmp").exists()
    assert not list(bag_out.parent.glob(f".{bag_out.name}.tmp*"))  # no temporary left behind
    before, after = _bag_messages(src), _bag_messages(bag_out)
    for topic, msgs in before.items():  # the input, unchanged
        assert [(t, raw) for t, _, raw, _ in msgs] == [(t, raw) for t, _, raw, _ in after[topic]]
    expected = {"/catpose/poses", "/catpose/markers"} | ({"/catpose/detections"} if kind != "ros1" else set())
    assert set(after) - set(before) == expected
    images = before["/camera/image_raw"]
    assert sum(len(p["objects"]) for p in preds) > 0
    for k, pred in enumerate(preds):
        t_img, img_msg = images[k][0], images[k][1]
        t, poses, _, _ = after["/catpose/poses"][k]
        assert t == t_img and poses.header.stamp == img_msg.header.stamp
        assert poses.header.frame_id == img_msg.header.frame_id == "camera"
        assert len(poses.poses) == len(pred["objects"])
        markers = after["/catpose/markers"][k][1].markers
        assert markers[0].action == 3 and len(markers) == 1 + len(pred["objects"])  # DELETEALL, then cuboids
        for obj, p, m in zip(pred["objects"], poses.poses, markers[1:], strict=True):
            kp_cv = gl_to_cv(np.array(obj["keypoints_3d"]))  # evaluator format: Objectron camera frame
            np.testing.assert_allclose([p.position.x, p.position.y, p.position.z], kp_cv[0], atol=1e-6)
            assert m.id == obj["track_id"] and m.ns == obj["category"] and m.type == 5 and len(m.points) == 24
            corners = np.array([[q.x, q.y, q.z] for q in m.points])
            np.testing.assert_allclose(np.unique(corners.round(5), axis=0),
                                       np.unique(kp_cv[1:].round(5), axis=0), atol=2e-5)
        if kind != "ros1":
            from catpose.tracking.bag_out import ros2_typestore

            store = ros2_typestore()
            raw = after["/catpose/detections"][k][2]
            dets = store.deserialize_cdr(raw, "vision_msgs/msg/Detection3DArray").detections
            assert [int(d.id) for d in dets] == [o["track_id"] for o in pred["objects"]]
            for d, obj in zip(dets, pred["objects"], strict=True):
                assert d.results[0].hypothesis.class_id == obj["category"]
                np.testing.assert_allclose(d.results[0].hypothesis.score, obj["score"], rtol=1e-6)
                np.testing.assert_allclose([d.bbox.size.x, d.bbox.size.y, d.bbox.size.z], obj["scale"], atol=1e-6)
    # the written bag is itself a valid input (one image topic, CameraInfo)
    assert len(list(iter_source(bag_out))) == FRAMES


def test_bag_out_errors(video, tmp_path, capsys):
    data, frames = video
    cam = frames[0].camera
    K = [cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1]
    ros1 = write_bag(tmp_path / "cam.bag", [f.image for f in frames[:2]], K, "ros1")
    mcap_dir = write_bag(tmp_path / "cam_mcap", [f.image for f in frames[:2]], K, "mcap")
    bare = tmp_path / "bare.mcap"
    shutil.copy(next(mcap_dir.glob("*.mcap")), bare)
    (tmp_path / "exists.bag").write_bytes(b"x")
    base = ["--weights", str(WEIGHTS), "--out", str(tmp_path / "o"), "--no-progress", "--no-video"]
    cases = [
        (data / "sequences", tmp_path / "x.bag", "is not a ROS bag"),
        (ros1, tmp_path / "exists.bag", "already exists"),
        (ros1, tmp_path / "folder_out", "give a path ending in .bag"),
        (mcap_dir, tmp_path / "x.bag", "give a path without a suffix"),
        (bare, tmp_path / "y", "no metadata.yaml"),
        (ros1, tmp_path / "missing" / "x.bag", "does not exist"),
    ]
    for src, bag_out, message in cases:
        assert main(["track", str(src), *base, "--bag-out", str(bag_out)]) == 2, message
        err = capsys.readouterr().err
        assert message in err and "Traceback" not in err
    assert main(["track", str(ros1), *base, "--bag-out", str(tmp_path / "z.bag"), "--pose-topic", "catpose"]) == 2
    assert "--pose-topic 'catpose'" in capsys.readouterr().err
    assert not (tmp_path / "o" / "predictions.jsonl").exists()  # refused before any work


def test_track_world_smoothing(video, tmp_path, capsys):
    """``--smoothing world`` uses the sequence's camera poses; a folder without them warns and
    falls back to the Kalman output."""
    import cv2

    data, frames = video
    runs = {}
    for smoothing in ("kalman", "world"):
        out = tmp_path / smoothing
        assert main(["track", str(data / "sequences"), "--weights", str(WEIGHTS), "--out", str(out),
                     "--no-progress", "--no-video", "--smoothing", smoothing]) == 0
        runs[smoothing] = _lines(out / "predictions.jsonl")
    assert "no camera poses" not in capsys.readouterr().err
    world = [o for p in runs["world"] for o in p["objects"]]
    assert len({o["track_id"] for o in world}) == 1 and len(world) >= FRAMES - 1
    later = [(a, b) for pa, pb in zip(runs["kalman"][1:], runs["world"][1:], strict=True)
             for a, b in zip(pa["objects"], pb["objects"], strict=False)]
    assert later and any(not np.allclose(a["keypoints_2d"], b["keypoints_2d"], atol=1e-3) for a, b in later)
    folder = tmp_path / "frames"
    folder.mkdir()
    for f in frames:
        cv2.imwrite(str(folder / f"{f.frame_id:04d}.png"), f.image[:, :, ::-1])
    cam = frames[0].camera
    assert main(["track", str(folder), "--weights", str(WEIGHTS), "--out", str(tmp_path / "folder"), "--no-progress",
                 "--no-video", "--smoothing", "world", "--intrinsics", f"{cam.fx},{cam.fy},{cam.cx},{cam.cy}"]) == 0
    assert "--smoothing world: " in capsys.readouterr().err


def test_track_bag_world_frame(video, tmp_path, capsys):
    """``--world-frame odom`` on a bag whose TF carries the sequence's camera poses (odom ->
    base_link per image, base_link -> camera_optical static) tracks as the Objectron sequence with
    its own camera poses does; a world frame TF does not know is a clean error."""
    from catpose.tracking.tf_buffer import invert_rigid, rigid
    from catpose.tracking.world import world_from_cv
    from tests.tracking.bag_helpers import image_stamp_ns

    data, frames = video
    cam = frames[0].camera
    assert all(f.camera.fx == cam.fx and f.camera.cx == cam.cx for f in frames)
    K = [cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1]
    T_base_from_optical = rigid(np.array([[0.0, 0, 1], [-1, 0, 0], [0, -1, 0]]), [0.1, 0.0, 0.3])
    tf = [(image_stamp_ns(i), "odom", "base_link",
           rigid(*world_from_cv(f.T_world_from_cam)) @ invert_rigid(T_base_from_optical))
          for i, f in enumerate(frames)]
    bag = write_bag(tmp_path / "cam.bag", [f.image for f in frames], K, "ros1", frame_id="camera_optical",
                    tf=tf, tf_static=[("base_link", "camera_optical", T_base_from_optical)])
    height = f"{frames[0].sample.objects[0].scale[1]:.6f}"  # metric poses (world smoothing needs them)
    base = ["--weights", str(WEIGHTS), "--no-progress", "--no-video", "--object-height", height]
    assert main(["track", str(bag), *base, "--out", str(tmp_path / "bag"), "--world-frame", "odom"]) == 0
    assert main(["track", str(data / "sequences"), *base, "--out", str(tmp_path / "seq"), "--no-plane"]) == 0
    assert "warning" not in capsys.readouterr().err
    got, ref = _lines(tmp_path / "bag" / "predictions.jsonl"), _lines(tmp_path / "seq" / "predictions.jsonl")
    assert len(got) == FRAMES and sum(len(p["objects"]) for p in got) >= FRAMES - 1
    for a, b in zip(ref, got, strict=True):
        assert [o["track_id"] for o in a["objects"]] == [o["track_id"] for o in b["objects"]]
        for oa, ob in zip(a["objects"], b["objects"], strict=True):
            np.testing.assert_allclose(oa["keypoints_2d"], ob["keypoints_2d"], atol=1e-3)
            np.testing.assert_allclose(oa["keypoints_3d"], ob["keypoints_3d"], atol=1e-4)
    two = [*base, "--max-frames", "2"]
    # a world frame TF never mentions: refused with the known frames
    assert main(["track", str(bag), *two, "--out", str(tmp_path / "o1"), "--world-frame", "map"]) == 2
    err = capsys.readouterr().err
    assert "cam.bag: --world-frame 'map' is not a frame of this bag's TF; the frames TF knows: base_link, " \
           "camera_optical, odom" in err and "Traceback" not in err
    # a camera frame TF does not know: one warning naming bag, frames and the known ones
    stray = write_bag(tmp_path / "stray.bag", [f.image for f in frames[:2]], K, "ros1", frame_id="cam_x",
                      tf=tf[:2], tf_static=[("base_link", "camera_optical", T_base_from_optical)])
    assert main(["track", str(stray), *two, "--out", str(tmp_path / "o2"), "--world-frame", "odom"]) == 0
    err = capsys.readouterr().err
    assert err.count("warning") == 1 and "stray.bag got a camera pose" in err and "'cam_x' to 'odom'" in err
    assert "the frames TF knows: base_link, camera_optical, odom" in err
    # a bag without --world-frame, --smoothing world asked for: the warning names the flag, and the
    # Kalman output it falls back to differs from the world-frame average
    assert main(["track", str(bag), *base, "--out", str(tmp_path / "o3"), "--smoothing", "world"]) == 0
    assert "has no camera poses (give --world-frame NAME" in capsys.readouterr().err
    kalman = _lines(tmp_path / "o3" / "predictions.jsonl")
    later = [(a, b) for pa, pb in zip(kalman[1:], got[1:], strict=True)
             for a, b in zip(pa["objects"], pb["objects"], strict=False)]
    assert later and any(not np.allclose(a["keypoints_2d"], b["keypoints_2d"], atol=1e-3) for a, b in later)
    # no metric cue (a bag has no ground plane): the world average cannot run, and says so
    no_height = ["--weights", str(WEIGHTS), "--no-progress", "--no-video", "--max-frames", "2"]
    assert main(["track", str(bag), *no_height, "--out", str(tmp_path / "o5"), "--world-frame", "odom"]) == 0
    assert "give --object-height H" in capsys.readouterr().err
    # not a bag
    assert main(["track", str(data / "sequences"), *two, "--out", str(tmp_path / "o4"), "--world-frame", "odom"]) == 2
    assert "--world-frame: " in capsys.readouterr().err

"""MediaPipe baseline: landmark order, lifting to a cuboid, the runner's JSONL contract, errors.

None of these need mediapipe, except the last test (skipped unless ``.venv-mediapipe`` exists).
"""

from __future__ import annotations

import ast
import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from catpose.baselines import mediapipe as mpb
from catpose.cli import main
from catpose.geometry.box import FLIP_PERMUTATION, UNIT_KEYPOINTS, Box
from catpose.geometry.camera import Camera, cv_to_gl
from catpose.geometry.iou import iou3d
from catpose.geometry.metrics import plane_scale

CAM = Camera(590.0, 600.0, 236.0, 322.0, 480, 640)
REPO = Path(__file__).resolve().parents[2]


def _load_runner():
    spec = importlib.util.spec_from_file_location("mediapipe_runner_under_test", mpb.RUNNER)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _scene(euler=(25, 40, -5), t=(0.05, 0.08, 0.9), scale=(0.09, 0.11, 0.12)):
    """A GT box in the OpenCV camera frame (metres) and its ground plane (Objectron frame)."""
    R = Rotation.from_euler("xyz", euler, degrees=True).as_matrix()
    box = Box(R, np.asarray(t, dtype=float), np.asarray(scale, dtype=float))
    kp_gl = cv_to_gl(box.keypoints)
    up_gl = cv_to_gl(R[:, 1])  # object +y, Objectron camera frame
    bottom_gl = cv_to_gl(box.keypoints[[1, 2, 5, 6]]).mean(axis=0)
    return box, kp_gl, bottom_gl, up_gl


def _aligned_iou(landmarks_px, camera=CAM, **scene_kw):
    """3D IoU of the lifted landmarks with the GT box, after the evaluator's plane rescaling."""
    box, kp_gl, center, normal = _scene(**scene_kw)
    pose = mpb.landmarks_to_pose(landmarks_px, camera, "cup", 0.9)
    if pose is None:
        return 0.0
    pred_gl = cv_to_gl(pose.keypoints_3d_cv)
    s = plane_scale(pred_gl, center, normal)
    return iou3d(pred_gl * s, kp_gl)


def test_landmark_order_is_objectron_order():
    # MediaPipe's BoxLandmark: LEFT/RIGHT = -/+x, BOTTOM/TOP = -/+y, BACK/FRONT = -/+z.
    for name, corner in zip(mpb.MEDIAPIPE_LANDMARK_NAMES, UNIT_KEYPOINTS, strict=True):
        assert mpb._name_to_unit_corner(name) == tuple(corner), name
    assert mpb.MEDIAPIPE_TO_CATPOSE == tuple(range(9))
    det = mpb.RunnerDetection(np.arange(18.0).reshape(9, 2), 0.5)
    np.testing.assert_array_equal(det.keypoints_2d, det.landmarks_2d_px)


@pytest.mark.parametrize(
    "scene", [{}, {"euler": (-30, 150, 10), "t": (-0.1, 0.05, 1.4), "scale": (0.3, 0.2, 0.45)}]
)
def test_lifted_landmarks_match_the_box_after_plane_rescaling(scene):
    box, *_ = _scene(**scene)
    landmarks = CAM.project(box.keypoints)  # MediaPipe order = catpose order
    pose = mpb.landmarks_to_pose(landmarks, CAM, "cup", 0.7)
    assert pose is not None and pose.scale_source == "none"
    assert pose.dims[1] == pytest.approx(1.0)
    np.testing.assert_allclose(pose.dims * box.scale[1], box.scale, rtol=1e-5)
    np.testing.assert_allclose(pose.keypoints_2d, landmarks, atol=1e-4)
    assert _aligned_iou(landmarks, **scene) > 0.999


def test_wrong_landmark_order_does_not_match():
    """The order matters: mirrored (left/right swapped) landmarks do not give the box back."""
    box, *_ = _scene()
    landmarks = CAM.project(box.keypoints)[list(FLIP_PERMUTATION)]
    assert _aligned_iou(landmarks) < 0.9


def test_lifting_uses_the_frames_intrinsics():
    """Landmarks from a 600 px camera lifted with MediaPipe-like wrong focal length lose IoU."""
    box, *_ = _scene(t=(0.12, 0.1, 0.6))
    landmarks = CAM.project(box.keypoints)
    wrong = Camera(240.0, 240.0, 240.0, 320.0, 480, 640)
    assert _aligned_iou(landmarks, camera=wrong, t=(0.12, 0.1, 0.6)) < 0.9
    assert _aligned_iou(landmarks, t=(0.12, 0.1, 0.6)) > 0.999


def test_landmarks_to_pose_rejects_bad_shape():
    with pytest.raises(ValueError, match=r"expected landmarks \(9, 2\), got \(8, 2\)"):
        mpb.landmarks_to_pose(np.zeros((8, 2)), CAM, "cup", 0.5)


def test_runner_imports_nothing_from_catpose():
    tree = ast.parse(mpb.RUNNER.read_text(encoding="utf-8"))
    names = [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
    names += [n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
    assert not [n for n in names if n.split(".")[0] == "catpose"]


def test_runner_jsonl_contract(tmp_path):
    runner = _load_runner()
    box, *_ = _scene()
    px = CAM.project(box.keypoints)
    norm = [(u / CAM.width, v / CAM.height) for u, v in px]  # what MediaPipe reports
    objects_px = [runner.landmarks_to_pixels(norm, CAM.width, CAM.height)]
    np.testing.assert_allclose(objects_px[0], px, atol=1e-9)
    x0, y0, x1, y1 = runner.box_of(objects_px[0][1:])
    dets = [(0.3, (400.0, 500.0, 470.0, 630.0)), (0.8, (x0 - 2, y0 - 2, x1 + 3, y1 + 1))]
    scores = runner.assign_scores(objects_px, dets, [], 0.5)
    assert scores == [(0.8, "detector")]
    assert runner.assign_scores(objects_px, [], [(0.66, (x0, y0, x1, y1))], 0.5) == [(0.66, "tracked")]
    assert runner.assign_scores(objects_px, [], [], 0.5) == [(0.5, "none")]
    header = {"format": runner.FORMAT, "mediapipe_version": "0.10.21", "model": "Cup", "mode": "static"}
    lines = [header, runner.frame_line(0, 480, 640, 31.5, objects_px, scores),
             runner.frame_line(1, 480, 640, 29.0, [], [])]
    path = tmp_path / "raw.jsonl"
    path.write_text("".join(json.dumps(x) + "\n" for x in lines), encoding="utf-8")
    out = mpb.read_runner_output(path)
    assert out.header["model"] == "Cup" and len(out.frames) == 2
    f0, f1 = out.frames
    assert (f0.index, f0.image_size, f0.time_ms) == (0, (480, 640), 31.5)
    assert f0.detections[0].score == 0.8 and f0.detections[0].score_source == "detector"
    np.testing.assert_allclose(f0.detections[0].landmarks_2d_px, px, atol=1e-3)
    assert f1.detections == ()
    assert mpb.RUNNER_FORMAT == runner.FORMAT


def test_read_runner_output_errors_name_line_and_field(tmp_path):
    path = tmp_path / "raw.jsonl"
    path.write_text('{"format": "other"}\n', encoding="utf-8")
    with pytest.raises(mpb.MediaPipeError, match=r"raw.jsonl:1: field 'format'"):
        mpb.read_runner_output(path)
    head = json.dumps({"format": mpb.RUNNER_FORMAT}) + "\n"
    bad = {"index": 0, "image_size": [480, 640], "time_ms": 3.0,
           "objects": [{"landmarks_2d_px": [[0, 0]] * 8, "score": 0.5}]}
    path.write_text(head + json.dumps(bad) + "\n", encoding="utf-8")
    with pytest.raises(mpb.MediaPipeError, match=r"raw.jsonl:2: field 'objects\[0\].landmarks_2d_px'"):
        mpb.read_runner_output(path)


def test_runner_without_mediapipe_fails_clearly(tmp_path):
    pytest.importorskip("numpy")
    if importlib.util.find_spec("mediapipe") is not None:
        pytest.skip("mediapipe is importable here")
    frames = tmp_path / "frames.jsonl"
    frames.write_text('{"index": 0, "path": "x.png"}\n', encoding="utf-8")
    cmd = [sys.executable, "-I", str(mpb.RUNNER), "--frames", str(frames), "--out",
           str(tmp_path / "o.jsonl"), "--model", "Cup"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 2
    assert "cannot import mediapipe" in proc.stderr and "make baseline-mediapipe" in proc.stderr
    frames.write_text('{"index": "a", "path": "x.png"}\n', encoding="utf-8")
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 2 and "frames.jsonl:1: field 'index'" in proc.stderr


def test_missing_venv_is_a_clear_error(tmp_path, capsys):
    with pytest.raises(mpb.MediaPipeError, match="make baseline-mediapipe"):
        mpb.find_python(tmp_path / "no-venv")
    img = tmp_path / "a.png"
    import cv2

    cv2.imwrite(str(img), np.zeros((64, 48, 3), np.uint8))
    rc = main(["baseline", "mediapipe", str(img), "--category", "cup", "--intrinsics", "50,50,24,32",
               "--venv", str(tmp_path / "no-venv"), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert rc == 2 and "no MediaPipe virtual environment" in err and "make baseline-mediapipe" in err


def test_cli_rejects_unknown_category_and_missing_intrinsics(tmp_path, capsys):
    img = tmp_path / "a.png"
    import cv2

    cv2.imwrite(str(img), np.zeros((64, 48, 3), np.uint8))
    rc = main(["baseline", "mediapipe", str(img), "--category", "bottle", "--out", str(tmp_path / "o")])
    assert rc == 2 and "shoe, chair, cup, camera only" in capsys.readouterr().err


def test_run_baseline_with_a_fake_runner(tmp_path):
    """The whole catpose side (frames → runner → lifting → evaluator file), runner faked in-process."""
    fake = tmp_path / "bin" / "python"
    fake.parent.mkdir()
    box, *_ = _scene()
    px = CAM.project(box.keypoints).round(3).tolist()
    # a stand-in 'python' that ignores the runner and writes one detection per frame
    fake.write_text(
        "#!" + sys.executable + "\n"
        "import json, sys\n"
        "a = sys.argv[1:]; frames = a[a.index('--frames') + 1]; out = a[a.index('--out') + 1]\n"
        "n = sum(1 for l in open(frames) if l.strip())\n"
        f"lines = [{{'format': {mpb.RUNNER_FORMAT!r}, 'model': a[a.index('--model') + 1]}}]\n"
        f"lines += [{{'index': i, 'image_size': [480, 640], 'time_ms': 5.0, 'objects': "
        f"[{{'landmarks_2d_px': {px}, 'score': 0.9}}]}} for i in range(n)]\n"
        "open(out, 'w').write(''.join(json.dumps(x) + '\\n' for x in lines))\n",
        encoding="utf-8",
    )
    fake.chmod(0o755)
    frames = [mpb.InputFrame("s", i, CAM, image=np.zeros((640, 480, 3), np.uint8)) for i in range(3)]
    res = mpb.run_baseline(iter(frames), "cup", tmp_path / "out", python=fake)
    assert (res.num_frames, res.num_objects, res.failed_lifts) == (3, 3, 0)
    from catpose.evaluation.formats import read_jsonl

    recs = read_jsonl(res.predictions, kind="pred")
    assert [r.frame_id for r in recs] == [0, 1, 2]
    obj = recs[0].objects[0]
    assert obj.category == "cup" and obj.score == 0.9 and obj.scale_source == "none"
    np.testing.assert_allclose(obj.keypoints_2d, px, atol=1e-2)
    timing = (tmp_path / "out" / "timing.csv").read_text().splitlines()
    assert timing[0].startswith("sequence_id,frame_id,mediapipe_ms") and len(timing) == 4
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["runner"]["model"] == "Cup"


VENV = REPO / mpb.DEFAULT_VENV


@pytest.mark.slow
@pytest.mark.skipif(not (VENV / "bin" / "python").exists(), reason="no .venv-mediapipe (make baseline-mediapipe)")
def test_real_mediapipe_on_the_coffee_photo(tmp_path):
    skimage_data = pytest.importorskip("skimage.data")
    import cv2

    names = subprocess.run(
        [str(VENV / "bin" / "python"), "-I", "-c",
         "from mediapipe.python.solutions.objectron import BoxLandmark as B; print(','.join(b.name for b in B))"],
        capture_output=True, text=True, check=True,
    ).stdout.strip()
    assert tuple(names.split(",")) == mpb.MEDIAPIPE_LANDMARK_NAMES
    img = tmp_path / "coffee.png"
    cv2.imwrite(str(img), skimage_data.coffee()[:, :, ::-1])  # 600x400
    out = tmp_path / "out"
    rc = main(["baseline", "mediapipe", str(img), "--category", "cup", "--intrinsics", "500,500,300,200",
               "--min-detection-confidence", "0.3", "--venv", str(VENV), "--out", str(out)])
    assert rc == 0
    from catpose.evaluation.formats import read_jsonl

    (rec,) = read_jsonl(out / "predictions.jsonl", kind="pred")
    assert len(rec.objects) == 1 and rec.objects[0].score > 0.3
    u, v = rec.objects[0].keypoints_2d[0]
    assert 200 < u < 400 and 100 < v < 300  # the cup is in the middle of the photo


@pytest.mark.parametrize("var, message", [("NPM", "npm not found"), ("PY", "py not found")])
def test_setup_script_names_what_is_missing(tmp_path, var, message):
    env = {"PATH": "/usr/bin:/bin", var: str(tmp_path / ("npm" if var == "NPM" else "py"))}
    if var == "NPM":
        env["PY"] = sys.executable  # any existing python passes the first check
    proc = subprocess.run(["bash", str(REPO / "scripts" / "setup_mediapipe.sh"), str(tmp_path / "venv")],
                          env=env, capture_output=True, text=True)
    assert proc.returncode == 1
    assert message in proc.stderr and "setup_mediapipe: error:" in proc.stderr
    assert not (tmp_path / "venv").exists()  # nothing built before the checks pass

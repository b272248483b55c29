"""`catpose predict` and `catpose export onnx` smoke tests on a tiny random-init checkpoint."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from catpose.cli import main
from catpose.evaluation.formats import read_jsonl

INTR = "150,150,80,60"


def _write_images(folder, n=2):
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(0)
    for i in range(n):
        cv2.imwrite(str(folder / f"img_{i}.png"), rng.integers(0, 256, (120, 160, 3), dtype=np.uint8))
    return folder


def test_predict_folder_writes_jsonl_and_overlays(tmp_path, tiny_checkpoint, capsys):
    src = _write_images(tmp_path / "imgs")
    out = tmp_path / "out"
    rc = main(["predict", str(src), "--weights", str(tiny_checkpoint), "--intrinsics", INTR,
               "--threshold", "0", "--object-height", "0.2", "--out", str(out)])
    assert rc == 0
    assert "2 frames" in capsys.readouterr().out
    records = read_jsonl(out / "predictions.jsonl", kind="pred")  # the evaluator reads it back
    assert [r.frame_id for r in records] == [0, 1] and records[0].sequence_id == "imgs"
    assert records[0].camera.fx == 150 and records[0].camera.size == (160, 120)
    obj = records[0].objects[0]
    assert obj.scale_source == "object_height" and obj.scale[1] == pytest.approx(0.2)
    assert np.all(obj.keypoints_3d[:, 2] < 0)  # Objectron frame: in front = z < 0
    line = json.loads((out / "predictions.jsonl").read_text().splitlines()[0])
    assert set(line) >= {"sequence_id", "frame_id", "intrinsics", "image_size", "objects"}
    pngs = sorted(p.name for p in (out / "overlays").iterdir())
    assert pngs == ["img_0.png.png", "img_1.png.png"]
    assert cv2.imread(str(out / "overlays" / "img_0.png.png")).shape == (120, 160, 3)


def test_predict_video(tmp_path, tiny_checkpoint):
    import av

    video = tmp_path / "clip.mp4"
    with av.open(str(video), "w") as container:
        stream = container.add_stream("mpeg4", rate=10)
        stream.width, stream.height, stream.pix_fmt = 160, 120, "yuv420p"
        rng = np.random.default_rng(0)
        for _ in range(3):
            frame = av.VideoFrame.from_ndarray(rng.integers(0, 256, (120, 160, 3), dtype=np.uint8), format="rgb24")
            for packet in stream.encode(frame):
                container.mux(packet)
        for packet in stream.encode():
            container.mux(packet)
    out = tmp_path / "vout"
    rc = main(["predict", str(video), "--weights", str(tiny_checkpoint), "--intrinsics", INTR,
               "--max-frames", "2", "--out", str(out)])
    assert rc == 0
    assert len(read_jsonl(out / "predictions.jsonl", kind="pred")) == 2
    assert (out / "overlays" / "frame_000001.png").is_file()


def test_predict_errors_are_clear(tmp_path, tiny_checkpoint, capsys):
    img = _write_images(tmp_path / "one", 1) / "img_0.png"
    with pytest.raises(SystemExit) as exc:  # argparse: a required option
        main(["predict", str(img), "--weights", str(tiny_checkpoint), "--out", str(tmp_path / "o")])
    assert exc.value.code == 2
    assert "the following arguments are required: --intrinsics" in capsys.readouterr().err
    rc = main(["predict", str(img), "--weights", str(tiny_checkpoint), "--intrinsics", "150,150",
               "--out", str(tmp_path / "o")])
    assert rc == 2 and "expected fx,fy,cx,cy" in capsys.readouterr().err
    rc = main(["predict", str(img), "--weights", str(tmp_path / "nope.pt"), "--intrinsics", INTR,
               "--out", str(tmp_path / "o")])
    assert rc == 2 and "nope.pt: no such file" in capsys.readouterr().err
    (tmp_path / "notes.txt").write_text("x")
    rc = main(["predict", str(tmp_path / "notes.txt"), "--weights", str(tiny_checkpoint), "--intrinsics",
               INTR, "--out", str(tmp_path / "o")])
    assert rc == 2 and "unknown file type '.txt'" in capsys.readouterr().err


def test_export_onnx_cli_then_predict_with_it(tmp_path, tiny_checkpoint, capsys):
    onnx_path = tmp_path / "tiny.onnx"
    rc = main(["export", "onnx", "--weights", str(tiny_checkpoint), "--out", str(onnx_path),
               "--input-size", "128,96"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "input 128x96" in text and "max abs diff" in text
    src = _write_images(tmp_path / "imgs", 1)
    rc = main(["predict", str(src), "--weights", str(onnx_path), "--intrinsics", INTR,
               "--threshold", "0", "--no-overlays", "--out", str(tmp_path / "o")])
    assert rc == 2 and "--backend onnx" in capsys.readouterr().err  # the backend is never guessed
    rc = main(["predict", str(src), "--weights", str(onnx_path), "--intrinsics", INTR, "--backend",
               "onnx", "--threshold", "0", "--no-overlays", "--out", str(tmp_path / "o")])
    assert rc == 0
    assert read_jsonl(tmp_path / "o" / "predictions.jsonl", kind="pred")[0].objects
    rc = main(["export", "onnx", "--weights", str(tiny_checkpoint), "--out", str(tmp_path / "x.onnx"),
               "--input-size", "100,96"])
    assert rc == 2 and "multiples of 32" in capsys.readouterr().err


# ---------------------------------------------------------------------------------------------
# Outputs: atomic, one-to-one with the input files, with the sub-class (issue 11)


def _predict(src, ckpt, out, *extra):
    return main(["predict", str(src), "--weights", str(ckpt), "--intrinsics", INTR, "--threshold", "0",
                 "--out", str(out), *extra])


def _folder_with_corrupt_image(tmp_path):
    src = tmp_path / "imgs"
    _write_images(src, 2)  # img_0.png, img_1.png
    (src / "img_05.png").write_bytes(b"\x89PNG\r\n\x1a\n not really")  # sorts between them
    return src


def test_predict_corrupt_image_fails_without_partial_outputs(tmp_path, tiny_checkpoint, capsys):
    src = _folder_with_corrupt_image(tmp_path)
    out = tmp_path / "out"
    assert _predict(src, tiny_checkpoint, out) == 2
    err = capsys.readouterr().err
    assert "img_05.png: cannot read this image" in err and "--skip-bad" in err
    assert not out.exists()  # no overlays of the frames before it, no predictions.jsonl
    # a failed run leaves an earlier result as it was
    assert _predict(src / "img_0.png", tiny_checkpoint, out) == 0
    before = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    assert _predict(src, tiny_checkpoint, out) == 2
    after = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    assert after == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging left


def test_predict_skip_bad_names_and_counts_skips(tmp_path, tiny_checkpoint, capsys):
    src = _folder_with_corrupt_image(tmp_path)
    out = tmp_path / "out"
    assert _predict(src, tiny_checkpoint, out, "--skip-bad") == 0
    text = capsys.readouterr().out
    assert "2 frames" in text and "skipped 1: img_05.png" in text
    lines = [json.loads(x) for x in (out / "predictions.jsonl").read_text().splitlines()]
    assert [(x["file"], x["frame_id"]) for x in lines] == [("img_0.png", 0), ("img_1.png", 2)]


def test_predict_same_stem_files_and_subfolders_map_one_to_one(tmp_path, tiny_checkpoint):
    src = tmp_path / "imgs"
    rng = np.random.default_rng(1)
    (src / "sub").mkdir(parents=True)
    for name in ("a.png", "a.jpg", "sub/a.png"):
        cv2.imwrite(str(src / name), rng.integers(0, 256, (120, 160, 3), dtype=np.uint8))
    out = tmp_path / "out"
    assert _predict(src, tiny_checkpoint, out) == 0
    lines = [json.loads(x) for x in (out / "predictions.jsonl").read_text().splitlines()]
    assert [x["file"] for x in lines] == ["a.jpg", "a.png", "sub/a.png"]
    assert len({x["frame_id"] for x in lines}) == 3
    overlays = sorted(p.relative_to(out / "overlays").as_posix() for p in (out / "overlays").rglob("*.png"))
    assert overlays == ["a.jpg.png", "a.png.png", "sub/a.png.png"]
    assert all("subclass" in o for x in lines for o in x["objects"])
    assert len(read_jsonl(out / "predictions.jsonl", kind="pred")) == 3  # extra fields are fine


def test_predict_writes_subclass_of_mug_channel(tmp_path):
    from catpose.models.centerpose import build_model
    from catpose.models.checkpoint import save_checkpoint
    from tests.inference.helpers import tiny_config

    torch = pytest.importorskip("torch")
    torch.manual_seed(0)
    cfg = tiny_config(categories=("cup", "mug"))
    ckpt = tmp_path / "mug.pt"
    save_checkpoint(ckpt, build_model(cfg.model).eval(), cfg, step=0)
    src = _write_images(tmp_path / "imgs", 1)
    assert _predict(src, ckpt, tmp_path / "out", "--no-overlays") == 0
    objects = json.loads((tmp_path / "out" / "predictions.jsonl").read_text())["objects"]
    assert {o["category"] for o in objects} == {"cup"}
    assert {o["subclass"] for o in objects} == {"mug", None}  # threshold 0: both channels


def test_predict_output_is_read_by_catpose_eval(tmp_path, tiny_checkpoint, capsys):
    from catpose.evaluation.formats import FrameRecord, ObjectRecord, write_jsonl

    src = _write_images(tmp_path / "imgs", 2)
    out = tmp_path / "out"
    assert _predict(src, tiny_checkpoint, out, "--object-height", "0.2", "--no-overlays") == 0
    preds = read_jsonl(out / "predictions.jsonl", kind="pred")
    gt = [FrameRecord(p.sequence_id, p.frame_id, (ObjectRecord(
        o.category, o.keypoints_2d, o.keypoints_3d, scale=o.scale, visibility=1.0),), p.camera,
        None, o.category) for p in preds for o in p.objects[:1]]  # the top detection as GT
    write_jsonl(tmp_path / "gt.jsonl", gt)
    capsys.readouterr()
    assert main(["eval", "--gt", str(tmp_path / "gt.jsonl"), "--pred", str(out / "predictions.jsonl"),
                 "--rescale", "none", "--symmetric", ""]) == 0
    assert "3D IoU" in capsys.readouterr().out


def test_predict_mixed_sizes_refused_or_rescaled(tmp_path, tiny_checkpoint, capsys):
    src = tmp_path / "imgs"
    src.mkdir()
    rng = np.random.default_rng(2)
    cv2.imwrite(str(src / "a.png"), rng.integers(0, 256, (120, 160, 3), dtype=np.uint8))
    cv2.imwrite(str(src / "b.png"), rng.integers(0, 256, (240, 320, 3), dtype=np.uint8))
    assert _predict(src, tiny_checkpoint, tmp_path / "o1") == 2
    err = capsys.readouterr().err
    assert "b.png: image is 320x240, expected 160x120 like a.png" in err and "--intrinsics-size" in err
    assert not (tmp_path / "o1").exists()
    assert _predict(src, tiny_checkpoint, tmp_path / "o2", "--intrinsics-size", "160,120") == 0
    recs = {r.frame_id: r.camera for r in read_jsonl(tmp_path / "o2" / "predictions.jsonl", kind="pred")}
    assert (recs[0].fx, recs[0].cx, recs[0].size) == (150, 80, (160, 120))
    assert (recs[1].fx, recs[1].cx, recs[1].cy, recs[1].size) == (300, 160, 120, (320, 240))


def test_predict_principal_point_outside_image_refused(tmp_path, tiny_checkpoint, capsys):
    src = _write_images(tmp_path / "imgs", 1)  # 160x120
    rc = main(["predict", str(src), "--weights", str(tiny_checkpoint), "--intrinsics", "150,150,900,60",
               "--out", str(tmp_path / "o")])
    assert rc == 2
    assert "principal point (cx, cy) = (900, 60) lies outside the 160x120 image" in capsys.readouterr().err
    rc = main(["predict", str(src), "--weights", str(tiny_checkpoint), "--intrinsics", "150,150,900,60",
               "--intrinsics-size", "1920,1440", "--no-overlays", "--out", str(tmp_path / "o")])
    assert rc == 0  # inside the 1920x1440 image they refer to


def test_predict_bad_options_are_one_line_errors(tmp_path, tiny_checkpoint, capsys, monkeypatch):
    import torch

    src = _write_images(tmp_path / "imgs", 1)
    (tmp_path / "file").write_text("x")
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    cases = {
        ("--device", "cuda"): "--device cuda: no CUDA GPU is available",
        ("--device", "gpu"): "--device 'gpu': expected cpu, cuda or cuda:N",
        ("--out", str(tmp_path / "file")): "is an existing file; expected a folder",
        ("--max-frames", "-1"): "--max-frames: expected 0 (all) or a positive number, got -1",
        ("--plane", "0,0,-1,0,0"): "--plane: expected cx,cy,cz,nx,ny,nz (6 numbers, a non-zero normal)",
        ("--plane", "0,0,-1,0,0,0"): "--plane: expected cx,cy,cz,nx,ny,nz (6 numbers, a non-zero normal)",
    }
    for extra, message in cases.items():
        argv = ["predict", str(src), "--weights", str(tiny_checkpoint), "--intrinsics", INTR,
                "--out", str(tmp_path / "o"), *extra]
        assert main(argv) == 2, extra
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1, err
    assert main(["predict", str(src), "--weights", str(tmp_path), "--intrinsics", INTR,
                 "--out", str(tmp_path / "o")]) == 2
    assert "is a folder; expected a file" in capsys.readouterr().err


def test_predict_help_marks_intrinsics_required(capsys):
    with pytest.raises(SystemExit):
        main(["predict", "--help"])
    usage = capsys.readouterr().out.split("\n\n")[0]
    assert "--intrinsics FX,FY,CX,CY" in usage and "[--intrinsics FX" not in usage


def test_export_onnx_carries_the_checkpoint_decoding_options(tmp_path, tiny_checkpoint, capsys):
    """The exported file decodes as the checkpoint does: its decode section and decode.yaml."""
    import shutil

    from catpose.inference.predictor import Predictor

    ckpt = shutil.copy(tiny_checkpoint, tmp_path / "best.pt")
    (tmp_path / "decode.yaml").write_text("hm_threshold: 0.2\nflip_test: true\n"
                                          "corner_spread: {shoe: 1.1}\n")
    onnx_path = tmp_path / "out" / "tiny.onnx"
    assert main(["export", "onnx", "--weights", str(ckpt), "--out", str(onnx_path), "--no-check"]) == 0
    want = Predictor.from_checkpoint(ckpt).decode_cfg
    assert want.corner_spread == {"shoe": 1.1} and want.flip_test
    got = Predictor.from_checkpoint(onnx_path, backend="onnx").decode_cfg
    assert got == want
    # a decode.yaml beside the ONNX file and explicit options still win, in that order
    (onnx_path.parent / "decode.yaml").write_text("hm_threshold: 0.4\n")
    assert Predictor.from_checkpoint(onnx_path, backend="onnx").decode_cfg == want.replace(hm_threshold=0.4)
    got = Predictor.from_checkpoint(onnx_path, backend="onnx", decode_cfg={"hm_threshold": 0.5}).decode_cfg
    assert got.hm_threshold == 0.5 and got.corner_spread == {"shoe": 1.1}


def test_predict_plane_reaches_the_predictor(tmp_path, tiny_checkpoint, monkeypatch):
    from catpose.inference.predictor import Predictor

    seen = []
    real = Predictor.predict

    def spy(self, image, camera, object_height=None, plane=None):
        seen.append(plane)
        return real(self, image, camera, object_height, plane)

    monkeypatch.setattr(Predictor, "predict", spy)
    src = _write_images(tmp_path / "imgs", 1)
    assert main(["predict", str(src), "--weights", str(tiny_checkpoint), "--intrinsics", INTR,
                 "--plane", "0,-0.3,-1.5,0,2,0", "--out", str(tmp_path / "o")]) == 0
    assert len(seen) == 1
    np.testing.assert_allclose(seen[0].center_gl, [0, -0.3, -1.5])
    np.testing.assert_allclose(seen[0].normal_gl, [0, 1, 0])  # normalised


def test_threshold_is_one_threshold_for_every_class(tmp_path, tiny_checkpoint, tiny_model):
    """``--threshold`` replaces a decode.yaml's per-class thresholds too: with every class at 0.99
    beside the checkpoint nothing is reported, with ``--threshold 0`` the random network's peaks are."""
    import shutil

    import yaml

    ckpt = tmp_path / "w" / "best.pt"
    ckpt.parent.mkdir()
    shutil.copy(tiny_checkpoint, ckpt)
    classes = list(tiny_model[1].model.categories)
    (ckpt.parent / "decode.yaml").write_text(yaml.safe_dump({"class_threshold": {c: 0.99 for c in classes}}))
    src = _write_images(tmp_path / "imgs", n=1)
    counts = {}
    for name, extra in (("table", []), ("one", ["--threshold", "0"])):
        out = tmp_path / name
        assert main(["predict", str(src), "--weights", str(ckpt), "--intrinsics", INTR, "--no-overlays",
                     "--out", str(out), *extra]) == 0
        counts[name] = sum(len(r.objects) for r in read_jsonl(out / "predictions.jsonl", kind="pred"))
    assert counts["table"] == 0 and counts["one"] > 0, counts
    assert main(["predict", str(src), "--weights", str(ckpt), "--intrinsics", INTR, "--threshold", "1.5",
                 "--out", str(tmp_path / "bad")]) == 2


@pytest.mark.parametrize("command", ["predict", "track"])
def test_decode_overrides_reach_predict_and_track(tmp_path, tiny_checkpoint, monkeypatch, command, capsys):
    """``--decode KEY=VALUE`` on predict and track (as on val): the predictor decodes with the changed field;
    an unknown field is a one-line error naming it."""
    from catpose.inference.predictor import Predictor

    seen = []
    real = Predictor.from_checkpoint.__func__

    def spy(cls, *a, **k):
        p = real(cls, *a, **k)
        seen.append(p.decode_cfg)
        return p

    monkeypatch.setattr(Predictor, "from_checkpoint", classmethod(spy))
    src = _write_images(tmp_path / "imgs", 1)
    args = [command, str(src), "--weights", str(tiny_checkpoint), "--intrinsics", INTR, "--threshold", "0.2",
            "--decode", "zoom_fill=0.4", "--decode", "zoom_class_fill={cup: 0}", "--out", str(tmp_path / "o")]
    assert main(args) == 0
    assert seen[0].zoom_fill == 0.4 and seen[0].zoom_class_fill == {"cup": 0.0} and seen[0].hm_threshold == 0.2
    assert main([*args[:-2], "--decode", "zoom_fil=0.4", "--out", str(tmp_path / "bad")]) == 2
    assert "zoom_fil" in capsys.readouterr().err

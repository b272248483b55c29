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
    assert pngs == ["img_0.png", "img_1.png"]
    assert cv2.imread(str(out / "overlays" / "img_0.png")).shape == (120, 160, 3)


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
    rc = main(["predict", str(img), "--weights", str(tiny_checkpoint), "--out", str(tmp_path / "o")])
    assert rc == 2
    assert "--intrinsics fx,fy,cx,cy is required" in capsys.readouterr().err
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

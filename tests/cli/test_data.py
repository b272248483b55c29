from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from catpose.cli import main
from catpose.data import write_example_shard, write_raw_sequence, write_sequence_shard


@pytest.fixture(scope="module")
def shard(tmp_path_factory, frames):
    p = tmp_path_factory.mktemp("cli") / "cup_train-00000-of-00001"
    write_example_shard(p, frames)
    return p


def test_inspect_summary(shard, frames, capsys):
    assert main(["data", "inspect", str(shard)]) == 0
    out = capsys.readouterr().out
    assert "forms: example (1 file)" in out
    assert f"frames: {len(frames)}" in out
    assert "sequences: 3" in out
    assert f"objects: {sum(len(s.objects) for s in frames)}" in out
    assert "cup" in out and "bottle" in out


@pytest.mark.parametrize("form", ["example", "sequence", "raw"])
def test_inspect_json_fields(tmp_path, form, sequences, cup_sequence, capsys):
    if form == "example":
        ref = [s for q in sequences for s in q]
        write_example_shard(tmp_path / "a-00000-of-00001", ref)
    elif form == "sequence":
        ref = [s for q in sequences for s in q]
        write_sequence_shard(tmp_path / "a-00000-of-00001", sequences)
    else:
        ref = cup_sequence
        write_raw_sequence(tmp_path, "cup", 1, 1, cup_sequence)
    assert main(["data", "inspect", str(tmp_path), "--json"]) == 0
    lines = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert len(lines) == len(ref)
    for d, s in zip(lines, ref, strict=True):
        assert set(d) == {"sequence_id", "frame_id", "image_size", "intrinsics", "objects"}
        assert d["sequence_id"] == s.sequence_id and d["frame_id"] == s.frame_id
        assert d["image_size"] == [48, 64]
        assert d["intrinsics"]["fx"] == pytest.approx(s.camera.fx, rel=1e-6)
        assert d["intrinsics"]["cy"] == pytest.approx(s.camera.cy, rel=1e-6)
        for o, a in zip(d["objects"], s.objects, strict=True):
            assert set(o) == {"category", "keypoints_2d", "keypoints_3d", "scale", "visibility"}
            np.testing.assert_allclose(o["keypoints_2d"], a.keypoints_2d, atol=1e-3)
            np.testing.assert_allclose(o["keypoints_3d"], a.keypoints_3d_gl, atol=1e-5)
            assert (
                np.asarray(o["keypoints_3d"])[:, 2].max() < 0
            )  # Objectron frame: in front is z < 0


def test_show_writes_png(shard, tmp_path, capsys):
    out = tmp_path / "f.png"
    assert main(["data", "show", str(shard), "--frame", "2", "--out", str(out)]) == 0
    img = cv2.imread(str(out))
    assert img is not None and min(img.shape[:2]) >= 480
    assert "frame 2" in capsys.readouterr().out
    assert main(["data", "show", str(shard), "--frame", "999", "--out", str(out)]) == 2
    assert "only 12 frame(s)" in capsys.readouterr().err


def test_skip_bad_reports_count(shard, tmp_path, capsys):
    from catpose.data.tfrecord import scan_offsets

    bad = tmp_path / "cup_train-00000-of-00001"
    raw = bytearray(shard.read_bytes())
    raw[scan_offsets(shard)[3] + 50] ^= 1
    bad.write_bytes(bytes(raw))
    assert main(["data", "inspect", str(bad)]) == 2
    assert "record 3 at byte" in capsys.readouterr().err
    assert main(["data", "inspect", str(bad), "--skip-bad"]) == 0
    out = capsys.readouterr().out
    assert "frames: 11" in out and "skipped: 1 bad" in out
    assert main(["data", "inspect", str(bad), "--skip-bad", "--json"]) == 0
    cap = capsys.readouterr()
    assert len(cap.out.splitlines()) == 11 and "skipped 1 bad" in cap.err


def test_missing_path_and_help(capsys):
    assert main(["data", "inspect", "/nonexistent/x"]) == 2
    assert "no such file" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["data", "show", "--help"])
    assert "--frame" in capsys.readouterr().out


def test_negative_limit_is_an_argument_error(shard, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["data", "inspect", str(shard), "--limit", "-1"])
    assert exc.value.code == 2
    assert "--limit: expected an integer >= 0, got -1" in capsys.readouterr().err


def test_json_into_a_closed_pipe_exits_quietly(shard):
    """``catpose data inspect --json | head`` must not end with a BrokenPipeError traceback."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    import catpose

    env = dict(os.environ, PYTHONPATH=str(Path(catpose.__file__).parents[1]))
    code = "import sys; from catpose.cli import main; sys.exit(main(sys.argv[1:]))"
    r, w = os.pipe()
    os.close(r)  # the reader has gone before the first line is written
    proc = subprocess.run(
        [sys.executable, "-c", code, "data", "inspect", str(shard), "--json"],
        stdout=w, stderr=subprocess.PIPE, env=env, timeout=120, check=False,
    )
    os.close(w)
    err = proc.stderr.decode()
    assert "Traceback" not in err and "BrokenPipeError" not in err, err
    assert proc.returncode == 0

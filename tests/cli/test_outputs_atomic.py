"""Result files are complete or absent: atomic writes, staged output folders, and clear
one-line errors for bad output paths / devices (issue 11, "Partial or lost outputs")."""

from __future__ import annotations

import pytest
import torch

from catpose.cli import main
from catpose.io import atomic_open, atomic_path, staged_dir, write_text_atomic

EXAMPLES = "src/catpose/evaluation/examples"


# ------------------------------------------------------------------------- catpose.io helpers


def test_atomic_open_keeps_the_old_file_when_the_writer_fails(tmp_path):
    path = tmp_path / "r.jsonl"
    write_text_atomic(path, "old\n")
    with pytest.raises(RuntimeError), atomic_open(path) as f:
        f.write("half")
        raise RuntimeError("reader failed")
    assert path.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.jsonl"]  # no temporary left
    with atomic_open(path) as f:
        f.write("new\n")
    assert path.read_text() == "new\n" and (path.stat().st_mode & 0o777) == 0o644


def test_atomic_path_keeps_the_suffix_and_refuses_a_folder(tmp_path):
    with atomic_path(tmp_path / "sub" / "o.png") as tmp:
        assert tmp.suffix == ".png" and tmp.parent == tmp_path / "sub"
        tmp.write_bytes(b"x")
    assert (tmp_path / "sub" / "o.png").read_bytes() == b"x"
    with pytest.raises(ValueError, match="is an existing folder"), atomic_path(tmp_path / "sub"):
        pass


def test_staged_dir_publishes_all_or_nothing(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt), staged_dir(out) as stage:
        (stage / "a.txt").write_text("a")
        raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []  # neither out nor the staging folder
    with staged_dir(out, replace_dirs=("overlays",)) as stage:
        (stage / "overlays").mkdir()
        (stage / "overlays" / "old.png").write_text("1")
        (stage / "keep.txt").write_text("k")
    with staged_dir(out, replace_dirs=("overlays",)) as stage:
        (stage / "overlays").mkdir()
        (stage / "overlays" / "new.png").write_text("2")
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*")) == [
        "keep.txt", "overlays", "overlays/new.png"]  # stale overlay gone, other files kept
    (tmp_path / "f").write_text("x")
    with pytest.raises(ValueError, match="is an existing file; expected a folder"), staged_dir(tmp_path / "f"):
        pass


# ------------------------------------------------------------------------- data export-gt


@pytest.fixture(scope="module")
def shard(tmp_path_factory):
    from catpose.data import write_example_shard
    from catpose.data.fixtures import make_fixture_samples

    samples = make_fixture_samples(6, 1, seed=0, size=(48, 64), categories=["cup"])
    path = tmp_path_factory.mktemp("data") / "cup_test-00000-of-00001"
    assert write_example_shard(path, samples, image_format="png") == 6
    return path


def test_export_gt_truncated_shard_leaves_no_partial_file(tmp_path, shard, capsys):
    trunc = tmp_path / "trunc-00000-of-00001"
    data = shard.read_bytes()
    trunc.write_bytes(data[: len(data) * 2 // 3])
    out = tmp_path / "gt.jsonl"
    assert main(["data", "export-gt", str(trunc), "--out", str(out)]) == 2
    assert "truncated" in capsys.readouterr().err
    assert not out.exists()
    out.write_text("earlier export\n")
    assert main(["data", "export-gt", str(trunc), "--out", str(out)]) == 2
    assert out.read_text() == "earlier export\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["gt.jsonl", trunc.name]
    assert main(["data", "export-gt", str(shard), "--out", str(out)]) == 0
    assert len(out.read_text().splitlines()) == 6


def test_export_gt_out_is_a_folder(tmp_path, shard, capsys):
    assert main(["data", "export-gt", str(shard), "--out", str(tmp_path)]) == 2
    assert "is an existing folder; expected a file name" in capsys.readouterr().err


# ------------------------------------------------------------------------- eval


def test_eval_failed_report_leaves_nothing(tmp_path, monkeypatch, capsys):
    import catpose.evaluation.report as report

    def broken_plot(*args, **kwargs):
        raise ValueError("plot failed")

    monkeypatch.setattr(report, "plot_ap_curves", broken_plot)
    out = tmp_path / "ev"
    rc = main(["eval", "--gt", f"{EXAMPLES}/gt.jsonl", "--pred", f"{EXAMPLES}/pred.jsonl",
               "--out", str(out)])
    assert rc == 2 and "plot failed" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []  # no metrics.md/csv/json written before the failure


def test_eval_bad_paths_are_one_line_errors(tmp_path, capsys):
    (tmp_path / "afile").write_text("x")
    (tmp_path / "bin.jsonl").write_bytes(b"\x80\x81\x82")
    gt, pred = f"{EXAMPLES}/gt.jsonl", f"{EXAMPLES}/pred.jsonl"
    cases = {
        ("--gt", gt, "--pred", pred, "--out", str(tmp_path / "afile")):
            "is an existing file; expected a folder",
        ("--rescore", str(tmp_path / "nope.jsonl")): "--rescore " + str(tmp_path / "nope.jsonl") + ": no such file",
        ("--gt", str(tmp_path), "--pred", pred): "is a folder; expected a file",
        ("--gt", gt, "--pred", str(tmp_path / "bin.jsonl")): "bin.jsonl: not a UTF-8 text file",
    }
    for argv, message in cases.items():
        assert main(["eval", *argv]) == 2, argv
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1, err


# ------------------------------------------------------------------------- val and export


@pytest.fixture(scope="module")
def ckpt(tmp_path_factory):
    from catpose.config import config_from_dict
    from catpose.models.centerpose import build_model
    from catpose.models.checkpoint import save_checkpoint

    torch.manual_seed(0)
    torch.set_num_threads(1)
    cfg = config_from_dict({"model": {
        "backbone": "mobilenetv3_small_100", "neck": "fpn", "deform": False, "neck_channels": 16,
        "head_conv": 16, "gru": False, "input_size": [64, 96], "categories": ["cup"],
    }})
    path = tmp_path_factory.mktemp("ckpt") / "tiny.pt"
    save_checkpoint(path, build_model(cfg.model).eval(), cfg, step=0)
    return path


def test_val_failure_half_way_leaves_no_outputs(tmp_path, ckpt, shard, monkeypatch, capsys):
    import catpose.evaluation as evaluation

    def broken_report(*args, **kwargs):
        raise ValueError("report failed")

    monkeypatch.setattr(evaluation, "write_report", broken_report)
    out = tmp_path / "val"
    rc = main(["val", "--weights", str(ckpt), "--data", str(shard), "--out", str(out)])
    assert rc == 2 and "report failed" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []  # gt.jsonl and pred_*.jsonl were written first before


def test_val_bad_options_are_one_line_errors(tmp_path, ckpt, shard, monkeypatch, capsys):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    (tmp_path / "afile").write_text("x")
    base = ["val", "--weights", str(ckpt), "--data", str(shard)]
    cases = {
        ("--out", str(tmp_path / "afile")): "is an existing file; expected a folder",
        ("--out", str(tmp_path / "o"), "--device", "cuda"): "--device cuda: no CUDA GPU is available",
        ("--out", str(tmp_path / "o"), "--max-frames", "-1"): "--max-frames: expected 0 (all)",
    }
    for argv, message in cases.items():
        assert main([*base, *argv]) == 2, argv
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1, err


def test_export_onnx_parity_failure_leaves_no_file_and_out_dir_refused(tmp_path, ckpt, monkeypatch, capsys):
    import catpose.cli.export as export_cli

    (tmp_path / "d.onnx").mkdir()
    assert main(["export", "onnx", "--weights", str(ckpt), "--out", str(tmp_path / "d.onnx")]) == 2
    assert "d.onnx: is an existing folder; expected a file name" in capsys.readouterr().err
    monkeypatch.setattr(export_cli, "parity_check", lambda *a, **k: 0.5)
    out = tmp_path / "m.onnx"
    assert main(["export", "onnx", "--weights", str(ckpt), "--out", str(out)]) == 2
    assert "differ from PyTorch by 5.00e-01" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.onnx"]  # no m.onnx, no temporary
    (tmp_path / "given.onnx").write_bytes(b"x")
    assert main(["export", "onnx", "--weights", str(tmp_path / "given.onnx"), "--out", str(out)]) == 2
    assert "already an ONNX model; expected a catpose checkpoint (.pt)" in capsys.readouterr().err


def test_unwritable_out_and_os_errors_are_one_line_errors(tmp_path, monkeypatch, capsys):
    import catpose.evaluation as evaluation

    gt, pred = f"{EXAMPLES}/gt.jsonl", f"{EXAMPLES}/pred.jsonl"
    assert main(["eval", "--gt", gt, "--pred", pred, "--out", "/proc/catpose_out"]) == 2
    err = capsys.readouterr().err
    assert "/proc/catpose_out: cannot write in /proc" in err and ".tmp" not in err

    def denied(path, **kwargs):
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setattr(evaluation, "read_jsonl", denied)
    assert main(["eval", "--gt", gt, "--pred", pred]) == 2
    assert "Permission denied: 'src/catpose/evaluation/examples/gt.jsonl'" in capsys.readouterr().err

"""The shell recipes in scripts/: valid bash, and bad settings refused before any work."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

SCRIPTS = sorted((Path(__file__).resolve().parents[1] / "scripts").glob("*.sh"))


@pytest.mark.parametrize("path", SCRIPTS, ids=lambda p: p.name)
def test_script_parses(path):
    r = subprocess.run(["bash", "-n", str(path)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize("script, env, message", [
    ("track_ablations.sh", {"VARIANTS": "seed bogus"}, "unknown variant 'bogus'"),
    ("gpu_recipe.sh", {"PRESET": "bogus"}, "PRESET=bogus unknown"),
    ("learning_speed_nine.sh", {"PAIR": "bogus"}, "PAIR must be r18 or objectron, got 'bogus'"),
])
def test_script_refuses_bad_settings(script, env, message, tmp_path):
    import os

    path = next(p for p in SCRIPTS if p.name == script)
    r = subprocess.run(["bash", str(path)], capture_output=True, text=True, timeout=60,
                       env={**os.environ, **env, "CATPOSE": str(tmp_path / "no-catpose")})
    assert r.returncode == 2 and message in r.stderr
    assert not list(tmp_path.iterdir())  # nothing was run or written


def _results(path: Path, frames: int, sf: float, sf_jit: float, modes: dict) -> None:
    import json

    m = {"single_frame": {"ap_iou3d_0.5": {"mean": sf}},
         "sf_ids": {"ap_iou3d_0.5": {"mean": sf}, "temporal": {"jitter_rot_deg": sf_jit}}}
    for name, (ap, jit) in modes.items():
        m[name] = {"ap_iou3d_0.5": {"mean": ap}, "temporal": {"jitter_rot_deg": jit}}
    path.mkdir(parents=True)
    (path / "results.json").write_text(json.dumps({"frames": frames, "modes": m}))


def test_track_choose_takes_the_best_worst_case_gain_among_halved_jitter(tmp_path):
    """scripts/track_choose.py: eligible = jitter ≤ half of single-frame's on both pools; chosen =
    the largest min(ΔAP) (ties within 0.005 → lower jitter); modes of several runs pooled."""
    root = Path(__file__).resolve().parents[1]
    # a: best on synthetic, loses on photoreal; b: good on both; c: best on both but jittery
    _results(tmp_path / "r1/syn", 100, 0.5, 8.0, {"cue:a": (0.9, 2.0), "cue:b": (0.6, 2.0)})
    _results(tmp_path / "r1/photo", 50, 0.4, 6.0, {"cue:a": (0.3, 2.0), "cue:b": (0.5, 2.0)})
    _results(tmp_path / "r2/syn", 100, 0.5, 8.0, {"cue:c": (0.95, 5.0), "cue:d": (0.602, 1.0)})
    _results(tmp_path / "r2/photo", 50, 0.4, 6.0, {"cue:c": (0.9, 2.0), "cue:d": (0.503, 1.0)})
    r = subprocess.run([sys.executable, str(root / "scripts/track_choose.py"), str(tmp_path / "r1"), str(tmp_path / "r2")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "chosen: cue:d" in r.stdout  # within 0.005 of b's +0.1 and smoother
    assert "| cue:c | +0.450 | +0.500 | +0.450 | 0.62, 0.33 | no |" in r.stdout
    _results(tmp_path / "r3/syn", 99, 0.5, 8.0, {"cue:e": (0.9, 1.0)})
    _results(tmp_path / "r3/photo", 50, 0.4, 6.0, {"cue:e": (0.9, 1.0)})
    r = subprocess.run([sys.executable, str(root / "scripts/track_choose.py"), str(tmp_path / "r1"), str(tmp_path / "r3")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode != 0 and "not on the same frames" in r.stderr


def test_track_seeds_groups_networks_by_recipe_over_training_seeds(tmp_path):
    """scripts/track_seeds.py: ΔAP per network against the first folder's single-frame rows; a
    recipe is the name without ``_sN``; mean ± sd over its seeds; other frame counts refused."""
    root = Path(__file__).resolve().parents[1]
    _results(tmp_path / "r1/syn", 100, 0.5, 8.0, {"cue:rec": (0.6, 2.0), "cue_raw:rec": (0.9, 8.0)})
    _results(tmp_path / "r2/syn", 100, 0.0, 1.0, {"cue:rec_s1": (0.7, 4.0), "cue:other_s1": (0.4, 2.0)})
    r = subprocess.run([sys.executable, str(root / "scripts/track_seeds.py"), "--sets", "syn",
                        str(tmp_path / "r1"), str(tmp_path / "r2")], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "| rec_s1 | +0.200 | 0.50 |" in r.stdout  # r2's own single-frame rows are not used
    assert "| rec | +0.150 ± 0.071 (n=2) |" in r.stdout
    assert "| other | -0.100 (n=1) |" in r.stdout and "cue_raw" not in r.stdout
    _results(tmp_path / "r3/syn", 99, 0.5, 8.0, {"cue:x": (0.9, 1.0)})
    r = subprocess.run([sys.executable, str(root / "scripts/track_seeds.py"), "--sets", "syn",
                        str(tmp_path / "r1"), str(tmp_path / "r3")], capture_output=True, text=True, timeout=60)
    assert r.returncode != 0 and "on 99 frames" in r.stderr


def test_pool_predictions_prefixes_sequence_ids_and_maps_file_names(tmp_path):
    """scripts/pool_predictions.py: gt and modes concatenated, ids prefixed by the set's label
    (two sets with the same sequence id stay apart); a missing file is refused by name."""
    import json

    root = Path(__file__).resolve().parents[1]
    for label, stem in (("a", "cue_x"), ("b", "cue_y")):
        (tmp_path / label).mkdir()
        for name in ("gt", stem):
            (tmp_path / label / f"{name}.jsonl").write_text(
                json.dumps({"sequence_id": "cup/0", "frame_id": 0, "objects": []}) + "\n")
    script = str(root / "scripts/pool_predictions.py")
    r = subprocess.run([sys.executable, script, str(tmp_path / "out"), f"a={tmp_path / 'a'}",
                        f"b={tmp_path / 'b'}", "--mode", "m=a:cue_x,b:cue_y"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    for name in ("gt", "m"):
        ids = [json.loads(line)["sequence_id"] for line in (tmp_path / "out" / f"{name}.jsonl").read_text().splitlines()]
        assert ids == ["a:cup/0", "b:cup/0"]
    r = subprocess.run([sys.executable, script, str(tmp_path / "out2"), f"a={tmp_path / 'a'}", "--mode", "cue_y"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode != 0 and "cue_y.jsonl: no such file" in r.stderr


def test_pool_videos_links_every_shard_once_and_refuses_a_missing_folder(tmp_path):
    root = Path(__file__).resolve().parents[1]
    for k, names in enumerate((["a", "b"], ["a"])):
        for n in names:
            (tmp_path / f"s{k}" / "cup").mkdir(parents=True, exist_ok=True)
            (tmp_path / f"s{k}" / "cup" / n).write_text(f"{k}{n}")
    script = str(root / "scripts/pool_videos.sh")
    r = subprocess.run(["bash", script, str(tmp_path / "pool"), str(tmp_path / "s0"), str(tmp_path / "s1")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    got = {p.name: p.read_text() for p in (tmp_path / "pool" / "cup").iterdir()}
    assert got == {"0_a": "0a", "0_b": "0b", "1_a": "1a"}
    r = subprocess.run(["bash", script, str(tmp_path / "pool2"), str(tmp_path / "s0"), str(tmp_path / "nope")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "no such folder" in r.stderr and not (tmp_path / "pool2").exists()


def test_make_nine_data_issues_the_documented_commands_and_refuses_an_unknown_part(tmp_path):
    import os
    import shlex

    root = Path(__file__).resolve().parents[1]
    calls = tmp_path / "calls.txt"
    fake = tmp_path / "fake-catpose"
    fake.write_text(f'#!/usr/bin/env bash\necho "$*" >> {shlex.quote(str(calls))}\n')
    fake.chmod(0o755)
    script = str(root / "scripts/make_nine_data.sh")
    env = {**os.environ, "CATPOSE": str(fake), "WORKERS": "3"}
    old_frame = tmp_path / "data/photoreal9_val/render/cup/0/frames/frame_0000.png"
    old_frame.parent.mkdir(parents=True)
    old_frame.write_bytes(b"png")
    r = subprocess.run(["bash", script, "synth", "photoreal", "trk", "synth13", "synth15"], capture_output=True, text=True,
                       timeout=60, env=env, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    lines = calls.read_text().splitlines()

    def arg(line, flag):
        words = line.split()
        return words[words.index(flag) + 1]

    got = [(line.split()[0], arg(line, "--out"), arg(line, "--seed")) for line in lines]
    assert got == [("synth", "data/synth9r", "0"), ("synth", "data/synth9r_b", "1"),
                   ("synth", "data/synth9r_c", "2"), ("synth", "data/synth9r_d", "3"),
                   ("synth", "data/synth9r_e", "4"), ("synth", "data/synth9r_f", "5"),
                   ("synth", "data/synth9r_cal", "7"), ("photoreal", "data/photoreal9_val", "1"),
                   ("photoreal", "data/photoreal9", "0"), ("photoreal", "data/photoreal9_val8", "1"),
                   ("photoreal", "data/photoreal9_val16", "1"),
                   ("synth", "data/trk9", "0"), ("synth", "data/synth9p_a", "11"),
                   ("synth", "data/synth9p_b", "12"), ("synth", "data/synth9p_c", "13"),
                   ("synth", "data/synth9q_a", "14"), ("synth", "data/synth9q_b", "15")]
    videos = {arg(line, "--out"): arg(line, "--videos-per-category") for line in lines if line.startswith("photoreal")}
    assert videos == {"data/photoreal9_val": "4", "data/photoreal9": "4", "data/photoreal9_val8": "8",
                      "data/photoreal9_val16": "16"}
    # each larger pool reuses the smaller one's renders (its first videos are the same scenes)
    assert (tmp_path / "data/photoreal9_val8/render/cup/0/frames/frame_0000.png").read_bytes() == b"png"
    assert (tmp_path / "data/photoreal9_val16/render/cup/0/frames/frame_0000.png").read_bytes() == b"png"
    train_only = {arg(line, "--out") for line in lines if "--split 1,0,0" in line}
    assert train_only == {f"data/synth9r_{x}" for x in ("b", "c", "d", "e", "f", "cal")} | {
        f"data/synth9p_{x}" for x in "abc"} | {f"data/synth9q_{x}" for x in "ab"}
    # stage 13's sets: rendered at the model's input, half of the surfaces plain
    assert all(arg(line, "--size") == "192,256" and arg(line, "--plain-surfaces") == "0.5"
               for line in lines if "synth9p_" in line)
    # stage 15's: the same size, the older textured surfaces
    assert all(arg(line, "--size") == "192,256" and "--plain-surfaces" not in line
               for line in lines if "synth9q_" in line)
    assert all(arg(line, "--size") == "144,192" for line in lines if "synth9r" in line)
    assert all(arg(line, "--workers") == "3" for line in lines[:6])
    assert "--sequences" in lines[-6]
    # evalsets: synth9r and the two photoreal sets the default is scored on, with the photoreal part's commands
    calls.unlink()
    r = subprocess.run(["bash", script, "evalsets"], capture_output=True, text=True, timeout=60, env=env, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    ev = calls.read_text().splitlines()
    assert ev[0] == lines[0] and sorted(ev[1:]) == sorted(
        line for line in lines if arg(line, "--out") in ("data/photoreal9", "data/photoreal9_val16"))
    calls.unlink()
    # the later training parts: new seeds each, none shared with any other set
    r = subprocess.run(["bash", script, "synth16", "synth18", "synth22"], capture_output=True, text=True, timeout=60,
                       env=env, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    later = calls.read_text().splitlines()
    assert [(arg(line, "--out"), arg(line, "--seed")) for line in later] == [
        ("data/synth9s_a", "16"), ("data/synth9s_b", "17"),
        ("data/synth9t_a", "18"), ("data/synth9t_b", "19"), ("data/synth9t_c", "20"), ("data/synth9t_d", "21"),
        ("data/synth9u_a", "22"), ("data/synth9u_b", "23"), ("data/synth9u_c", "24"), ("data/synth9u_d", "25")]
    assert all(arg(line, "--size") == "240,320" and "--split 1,0,0" in line for line in later[2:])
    train_seeds = [arg(line, "--seed") for line in lines + later
                   if line.startswith("synth") and arg(line, "--out") not in ("data/synth9r", "data/trk9")]
    assert len(set(train_seeds)) == len(train_seeds) and "0" not in train_seeds  # 0: the val/test sets' seed
    calls.unlink()
    # hires: synth9r's command (seed, split, objects) at Objectron's 480x640, into its own folder
    r = subprocess.run(["bash", script, "hires"], capture_output=True, text=True, timeout=60, env=env, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    (hires,) = calls.read_text().splitlines()
    assert arg(hires, "--out") == "data/synth9r_hr" and arg(hires, "--size") == "480,640"
    assert hires.replace("data/synth9r_hr", "data/synth9r").replace("480,640", "144,192") == lines[0]
    calls.unlink()
    failing = tmp_path / "failing-catpose"  # a lane that fails fails the script
    failing.write_text('#!/usr/bin/env bash\n[[ "$*" != *photoreal9_val16* ]]\n')
    failing.chmod(0o755)
    r = subprocess.run(["bash", script, "evalsets"], capture_output=True, text=True, timeout=60,
                       env={**env, "CATPOSE": str(failing)}, cwd=tmp_path)
    assert r.returncode != 0
    r = subprocess.run(["bash", script, "synth", "bogus"], capture_output=True, text=True, timeout=60,
                       env=env, cwd=tmp_path)
    assert r.returncode == 2 and "unknown part 'bogus'" in r.stderr
    assert not calls.exists()  # refused before any command ran


def test_prediction_sheet_draws_one_tile_per_chosen_frame(cup_shoe_shard, tmp_path, capsys):
    import importlib.util

    import cv2

    path = Path(__file__).resolve().parents[1] / "scripts" / "prediction_sheet.py"
    spec = importlib.util.spec_from_file_location("prediction_sheet", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    out = tmp_path / "sheet.png"
    assert module.main(["--data", str(cup_shoe_shard), "--every", "2", "--cols", "2", "--out", str(out)]) == 0
    assert "(2 frames)" in capsys.readouterr().out
    sheet = cv2.imread(str(out))
    assert sheet is not None and sheet.shape[1] > sheet.shape[0]  # two tiles side by side
    assert module.main(["--data", str(tmp_path / "missing"), "--out", str(tmp_path / "x.png")]) == 1
    assert "no Objectron Example shards" in capsys.readouterr().err


def test_complete_candidate_rules():
    """scripts/complete_candidate.py's decisions (the stage rules of docs/results.md)."""
    import doctest
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "scripts" / "complete_candidate.py"
    spec = importlib.util.spec_from_file_location("complete_candidate", path)
    cc = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cc)
    assert doctest.testmod(cc).failed == 0
    fp = {"syn": {0.3: 0.08, 0.33: 0.06, 0.35: 0.06}, "photo": {0.3: 0.01, 0.33: 0.01, 0.35: 0.01}}
    assert cc.lowest_within((0.3, 0.33, 0.35), fp) == 0.35  # none within: the highest
    per = {"syn": {0.3: {"cup": 0.2}, 0.35: {"cup": 0.1}, 0.5: {"cup": 0.07}},
           "photo": {0.3: {"cup": 0.0}, 0.35: {"cup": 0.0}, 0.5: {"cup": 0.0}}}
    assert cc.class_thresholds(0.3, per, options=(0.35, 0.5)) == {"cup": 0.5}  # none brings it down
    assert not cc.keep({"syn": (0.2, 0.0), "photo": (0.3, 0.0)}, {"syn": (0.204, 0.0), "photo": (0.3, 0.0)})
    per = {"syn": {0.3: {"cup": 0.045}, 0.35: {"cup": 0.03}}, "photo": {0.3: {"cup": 0.0}, 0.35: {"cup": 0.0}}}
    assert cc.class_thresholds(0.3, per, options=(0.35,)) == {}  # within 0.05
    assert cc.class_thresholds(0.3, per, options=(0.35,), limit=0.04) == {"cup": 0.35}  # the stage-13 margin


def test_class_margin_only_raises_thresholds(tmp_path, capsys):
    import doctest
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "scripts" / "class_margin.py"
    spec = importlib.util.spec_from_file_location("class_margin", path)
    cm = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cm)
    assert doctest.testmod(cm).failed == 0
    fp = {"syn": {0.3: {"cup": 0.06}, 0.45: {"cup": 0.06}, 0.5: {"cup": 0.06}},
          "photo": {0.3: {"cup": 0.0}, 0.45: {"cup": 0.0}, 0.5: {"cup": 0.0}}}
    raise_ = cm.cc.class_thresholds
    assert raise_(0.3, fp, options=(0.45, 0.5), limit=0.04, current={"cup": 0.45}) == {"cup": 0.5}
    assert raise_(0.3, fp, options=(0.45, 0.5), limit=0.04, current={"cup": 0.5}) == {"cup": 0.5}  # never lowered
    decode = tmp_path / "decode.yaml"
    decode.write_text("hm_threshold: 0.3\n")
    assert cm.main([str(tmp_path), str(decode), "--out", str(tmp_path / "new.yaml")]) == 1
    assert "no catpose val predictions" in capsys.readouterr().err
    decode.write_text("flip_test: true\n")
    assert cm.main([str(tmp_path), str(decode), "--out", str(tmp_path / "new.yaml")]) == 1
    assert "numeric hm_threshold" in capsys.readouterr().err
    decode.write_text("hm_threshold: 0.3\n")
    for extra in ([], ["--out", str(tmp_path / "new.yaml"), "--given", str(decode)]):
        assert cm.main([str(tmp_path), str(decode), *extra]) == 1
        assert "exactly one of --out (fit) and --given (score)" in capsys.readouterr().err
    assert cm.main([str(tmp_path), str(decode), "--given", str(decode), "--sets", "hr"]) == 1
    assert f"{tmp_path}/hr/disp_heatmap/per_frame.jsonl" in capsys.readouterr().err
    assert cm.main([str(tmp_path), str(decode), "--given", str(decode), "--sets", ","]) == 1
    assert "--sets: expected" in capsys.readouterr().err


def test_apply_stage_rule_refuses_missing_inputs_before_any_work(tmp_path):
    root = Path(__file__).resolve().parents[1]
    script = str(root / "scripts/apply_stage_rule.sh")
    r = subprocess.run(["bash", script, "a", "b"], capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert r.returncode == 2 and "usage:" in r.stderr
    r = subprocess.run(["bash", script, "runs/x", "runs/o", "d/syn", "d/photo"], capture_output=True, text=True,
                       timeout=60, cwd=tmp_path)
    assert r.returncode == 2 and "no d/syn/disp_heatmap/per_frame.jsonl" in r.stderr
    for s in ("syn", "photo"):
        (tmp_path / "d" / s / "disp_heatmap").mkdir(parents=True)
        (tmp_path / "d" / s / "disp_heatmap/per_frame.jsonl").write_text("")
    (tmp_path / "runs/x").mkdir(parents=True)
    (tmp_path / "runs/x/snap_030min.pt").write_bytes(b"")
    r = subprocess.run(["bash", script, "runs/x", "runs/o", "d/syn", "d/photo"], capture_output=True, text=True,
                       timeout=60, cwd=tmp_path)
    assert r.returncode == 2 and "no runs/x/snap_045min.pt: has the run finished?" in r.stderr
    assert not (tmp_path / "runs/o_sel").exists()


def test_class_margin_base_fits_the_table_from_scratch(tmp_path, capsys):
    """``--base T``: every category starts at T, a category with false positives above the limit at T gets the
    lowest grid threshold that brings it within on both sets, the others stay at T (lowered from the table)."""
    import importlib.util

    import yaml

    from catpose.evaluation.report import write_per_frame
    from catpose.evaluation.results import FrameCensus, FrameEvaluation, PredictionErrors

    path = Path(__file__).resolve().parents[1] / "scripts" / "class_margin.py"
    spec = importlib.util.spec_from_file_location("class_margin", path)
    cm = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cm)
    for s in ("syn", "photo"):
        frames, census = [], []
        for k in range(8):
            cat, other = ("cup", "shoe") if k % 2 else ("shoe", "cup")
            # a true detection at 0.27 (kept at base 0.25, lost at 0.30) and, on the shoe frames, a false
            # "cup" at 0.32 (so cup is within the limit only from 0.33 on)
            frames.append(FrameEvaluation(f"{cat}/v{k}", 0, cat, 1, (PredictionErrors(0.27, 0, 0.9),), (0,)))
            census.append(FrameCensus(f"{cat}/v{k}", 0, (cat,), {other: (0.32,) if other == "cup" else ()}))
        out = tmp_path / "run" / s / "disp_heatmap" / "per_frame.jsonl"
        out.parent.mkdir(parents=True)
        write_per_frame(tuple(frames), out, tuple(census))
    decode = tmp_path / "decode.yaml"
    decode.write_text("hm_threshold: 0.3\nflip_test: true\nclass_threshold:\n  cup: 0.35\n  shoe: 0.35\n")
    new = tmp_path / "new.yaml"
    assert cm.main([str(tmp_path / "run"), str(decode), "--base", "0.25", "--limit", "0.04", "--out", str(new)]) == 0
    printed = capsys.readouterr().out
    fitted = yaml.safe_load(new.read_text())
    assert fitted["hm_threshold"] == 0.25 and fitted["flip_test"] is True
    assert fitted["class_threshold"] == {"cup": 0.33}  # shoe lowered to the base, cup the lowest within
    assert "syn: mean AP 0.0000 -> 0.5000" in printed  # shoes found again at 0.25; cups lost at 0.33
    w = tmp_path / "w"
    assert cm.main([str(tmp_path / "run"), str(decode), "--given", str(new), "--write", str(w)]) == 0
    assert "syn: mean AP 0.0000 -> 0.5000" in capsys.readouterr().out  # the given file's base, 0.25, applies
    from catpose.evaluation import aggregate
    from catpose.evaluation.report import read_per_frame_file

    frames, census = read_per_frame_file(w / "photo" / "disp_heatmap" / "per_frame.jsonl")
    assert aggregate(frames, census=census).ap("iou3d") == pytest.approx({"cup": 0.0, "shoe": 1.0, "mean": 0.5})
    assert not any(c.negative_scores for c in census)  # the false cups at 0.32 are below cup's 0.33
    for bad in (["--base", "0.6", "--out", str(new)], ["--base", "0.25", "--given", str(new)]):
        assert cm.main([str(tmp_path / "run"), str(decode), *bad]) == 1
        assert "--base" in capsys.readouterr().err


def test_s29_compose_takes_the_listed_categories_from_the_first_run(tmp_path, capsys):
    """scripts/rules/s29_compose.py: the records of ``--take`` from A, the rest from B; refused when the census
    (the scores) differ or the runs hold other frames."""
    import importlib.util

    from catpose.evaluation.report import read_per_frame_file, write_per_frame
    from catpose.evaluation.results import FrameCensus, FrameEvaluation, PredictionErrors

    path = Path(__file__).resolve().parents[1] / "scripts" / "rules" / "s29_compose.py"
    spec = importlib.util.spec_from_file_location("s29_compose", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)

    def run(name, iou, census_score=0.4, frames=("chair", "cup")):
        recs = tuple(FrameEvaluation(f"{c}/v0", 0, c, 1, (PredictionErrors(0.9, 0, iou),), (0,)) for c in frames)
        census = tuple(FrameCensus(f"{c}/v0", 0, (c,), {"shoe": (census_score,)}) for c in frames)
        out = tmp_path / name / "per_frame.jsonl"
        out.parent.mkdir(parents=True, exist_ok=True)
        write_per_frame(recs, out, census)
        return str(out)

    a, b = run("a", 0.3), run("b", 0.7)
    out = tmp_path / "c" / "per_frame.jsonl"
    assert mod.main([a, b, "--take", "chair", "--out", str(out)]) == 0
    frames, census = read_per_frame_file(out)
    assert {f.category: f.predictions[0].iou3d for f in frames} == {"chair": 0.3, "cup": 0.7}
    assert len(census) == 2
    assert mod.main([a, run("d", 0.7, census_score=0.5), "--take", "chair", "--out", str(out)]) == 1
    assert "frame census" in capsys.readouterr().err
    assert mod.main([a, run("e", 0.7, frames=("cup",)), "--take", "chair", "--out", str(out)]) == 1
    assert "different (frame, category) records" in capsys.readouterr().err

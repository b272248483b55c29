"""The paired bootstrap over videos (catpose.evaluation.bootstrap) and ``catpose eval --compare``."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from catpose.evaluation import aggregate
from catpose.evaluation.bootstrap import _pool, mean_over_sets, paired_bootstrap
from catpose.evaluation.report import write_per_frame
from catpose.evaluation.results import (
    FrameCensus,
    FrameEvaluation,
    PredictionErrors,
    default_metric_specs,
)

CATS = ("bottle", "cup", "shoe")


def _frames(seed: int, num_seqs: int = 6, frames_per_seq: int = 3, skill: float = 0.5) -> list[FrameEvaluation]:
    """Frames of ``num_seqs`` videos; video ``s`` shows category ``CATS[s % 3]`` (1–2 instances),
    with matched, duplicate and unmatched predictions whose IoU grows with ``skill``."""
    rng = np.random.default_rng(seed)
    out = []
    for s in range(num_seqs):
        cat = CATS[s % len(CATS)]
        for k in range(frames_per_seq):
            n = int(rng.integers(1, 3))
            preds = []
            for g in range(n):
                if rng.random() < 0.8:
                    preds.append(PredictionErrors(float(rng.random()), g, float(np.clip(rng.normal(skill, 0.2), 0, 1))))
            if preds and rng.random() < 0.3:  # a duplicate of the first instance
                preds.append(PredictionErrors(float(rng.random()), 0, float(rng.random())))
            if rng.random() < 0.4:  # unmatched
                preds.append(PredictionErrors(float(rng.random())))
            out.append(FrameEvaluation(f"{cat}/v{s}", k, cat, n, tuple(preds), tuple(range(n))))
    return out


def _census(frames, seed: int) -> list[FrameCensus]:
    """One census line per frame: its category present, false positives of the others."""
    rng = np.random.default_rng(seed)
    return [FrameCensus(f.sequence_id, f.frame_id, (f.category,),
                        {c: tuple(rng.random(int(rng.integers(0, 2)))) for c in CATS if c != f.category})
            for f in frames]


def _ap(frames) -> dict[str, float]:
    return aggregate(frames).ap("iou3d")


def test_point_estimates_are_the_evaluators_ap():
    a, b = _frames(0), _frames(0, skill=0.6)
    b = [dataclasses.replace(f, predictions=g.predictions) for f, g in zip(a, b, strict=True)]
    res = paired_bootstrap([a, b], ["a", "b"], num_samples=5)
    for r, frames in enumerate((a, b)):
        want = _ap(frames)
        assert res.point[r, -1] == pytest.approx(want["mean"], abs=1e-12)
        for i, c in enumerate(res.categories):
            assert res.point[r, i] == pytest.approx(want[c], abs=1e-12)
    assert res.categories == CATS and res.num_sequences == 6 and res.strata == 3


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.lists(st.integers(0, 3), min_size=6, max_size=6))
def test_a_resampled_draw_equals_the_evaluator_on_the_duplicated_videos(seed, copies):
    """Taking video s copies[s] times scores as the evaluator does on a data set where each copy
    is a video of its own."""
    frames = _frames(seed)
    seqs = sorted({f.sequence_id for f in frames})
    dup = [dataclasses.replace(f, sequence_id=f"{f.sequence_id}#{j}")
           for f in frames for j in range(copies[seqs.index(f.sequence_id)])]
    spec = default_metric_specs()["iou3d"]
    for c in CATS:
        by_seq = [[f for f in frames if f.sequence_id == s and f.category == c] for s in seqs]
        got = _pool(by_seq, spec).ap(np.array(copies))
        want = _ap([f for f in dup if f.category == c]).get(c, math.nan) if any(f.category == c for f in dup) else math.nan
        assert (math.isnan(got) and math.isnan(want)) or got == pytest.approx(want, abs=1e-12)


def test_identical_runs_differ_by_zero_and_draws_are_reproducible():
    a = _frames(1)
    res = paired_bootstrap([a, list(a)], num_samples=50, seed=3)
    assert np.all(res.draws[:, 0] == res.draws[:, 1])
    p, lo, hi, share = res.difference(1, 0)
    assert p == lo == hi == 0.0 and share == 0.0
    again = paired_bootstrap([a, list(a)], num_samples=50, seed=3)
    assert np.array_equal(res.draws, again.draws)
    other = paired_bootstrap([a, list(a)], num_samples=50, seed=4)
    assert not np.array_equal(res.draws, other.draws)
    # every draw keeps every category (videos are resampled within their category's stratum)
    assert np.isfinite(res.draws).all()
    # the draws spread around the point estimate
    point, low, high = res.interval(0)
    assert low < point < high


def test_a_better_run_is_ahead_in_most_draws():
    a = _frames(2, num_seqs=12, skill=0.45)
    better = [dataclasses.replace(f, predictions=tuple(dataclasses.replace(p, iou3d=min(1.0, p.iou3d + 0.15))
                                                        if p.matched else p for p in f.predictions)) for f in a]
    res = paired_bootstrap([a, better], num_samples=200)
    p, lo, hi, share = res.difference(1, 0)
    assert p > 0 and lo >= 0 and share > 0.9


def test_runs_on_other_ground_truth_are_refused():
    a = _frames(0)
    b = _frames(0)[:-1]
    with pytest.raises(ValueError, match="'run1' was not scored on the same ground truth"):
        paired_bootstrap([a, b], num_samples=2)
    with pytest.raises(ValueError, match="num_samples"):
        paired_bootstrap([a], num_samples=0)
    with pytest.raises(ValueError, match="no runs"):
        paired_bootstrap([])


def test_false_positives_per_negative_frame_are_the_evaluators_and_resampled():
    a = _frames(3, num_seqs=9)
    census = _census(a, 0)
    for thr in (None, 0.5):
        res = paired_bootstrap([a, a], num_samples=100, census=[census, census], fp_threshold=thr)
        want = aggregate(a, census=census, fp_threshold=thr).fp_rate("negative")
        for i, c in enumerate(res.categories):
            assert res.fp_point[0, i] == pytest.approx(want[c], abs=1e-12)
        assert res.fp_point[0, -1] == pytest.approx(want["mean"], abs=1e-12)
        point, low, high = res.fp_interval(0)
        assert low <= point <= high and low < high
        assert np.array_equal(res.fp_draws[:, 0], res.fp_draws[:, 1])
    other = _census(a, 1)  # other false positives, the same ground truth: accepted
    paired_bootstrap([a, a], num_samples=2, census=[census, other])
    first = census[0]
    extra = next(c for c in CATS if c not in first.present)
    moved = [FrameCensus(first.sequence_id, first.frame_id, (*first.present, extra),
                         {c: v for c, v in first.negative_scores.items() if c != extra}), *census[1:]]
    with pytest.raises(ValueError, match="frame census differs"):
        paired_bootstrap([a, a], num_samples=2, census=[census, moved])
    with pytest.raises(ValueError, match="without the frame census"):
        paired_bootstrap([a], num_samples=2).fp_interval(0)


def test_mean_over_sets_averages_the_draws():
    r1 = paired_bootstrap([_frames(0), _frames(0)], num_samples=20, seed=0)
    r2 = paired_bootstrap([_frames(5), _frames(5)], num_samples=20, seed=1)
    m = mean_over_sets([r1, r2])
    assert m.point[:, 0] == pytest.approx((r1.point[:, -1] + r2.point[:, -1]) / 2)
    assert m.draws[:, :, 0] == pytest.approx((r1.draws[:, :, -1] + r2.draws[:, :, -1]) / 2)
    with pytest.raises(ValueError, match="same runs"):
        mean_over_sets([r1, paired_bootstrap([_frames(0)], num_samples=20)])


def test_cli_compare_prints_the_table_and_refuses_uneven_sets(tmp_path, capsys):
    from catpose.cli import main

    paths = {}
    for name, frames in (("a1", _frames(0)), ("b1", _frames(0)), ("a2", _frames(7)), ("b2", _frames(7))):
        paths[name] = tmp_path / f"{name}.jsonl"
        write_per_frame(tuple(frames), paths[name], tuple(_census(frames, 0)))
    rc = main(["eval", "--compare", str(paths["a1"]), str(paths["b1"]), "--compare", str(paths["a2"]),
               str(paths["b2"]), "--names", "old,new", "--bootstrap", "30", "--out", str(tmp_path / "out")])
    out = capsys.readouterr().out
    assert rc == 0
    assert "| mean of the sets |" in out and "new − old" in out and "+0.0000 [+0.0000, +0.0000]" in out
    assert "false positives per negative frame, set1 [95 %]" in out
    assert (tmp_path / "out/bootstrap.md").read_text().startswith("paired bootstrap over videos")
    assert (tmp_path / "out/bootstrap.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rc = main(["eval", "--compare", str(paths["a1"]), str(paths["b1"]), "--compare", str(paths["a2"])])
    assert rc != 0
    assert "every data set needs the same runs" in capsys.readouterr().err
    rc = main(["eval", "--compare", str(paths["a1"]), str(paths["b1"]), "--names", "x"])
    assert rc != 0
    assert "--names: expected 2 comma-separated names" in capsys.readouterr().err

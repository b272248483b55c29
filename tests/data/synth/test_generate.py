"""Sharded generation: determinism, resumability, instance-disjoint splits, the Objectron format."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from catpose.data import read_samples
from catpose.data.synth import SynthConfig, generate_dataset, plan, split_counts
from catpose.data.synth.video import split_of_instance_seed

CLI = [sys.executable, "-c", "import sys; from catpose.cli import main; sys.exit(main(sys.argv[1:]))"]
SMALL = dict(videos=4, frames=2, size=(48, 64), max_distractors=1, occluder_prob=0.5, videos_per_shard=1)


def _digest(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


def test_same_seed_same_bytes_across_worker_counts(tmp_path, renderer):
    cfg = SynthConfig(categories=("cup", "shoe"), seed=3, **SMALL)
    generate_dataset(cfg, tmp_path / "a", workers=1, progress=False)
    generate_dataset(cfg, tmp_path / "b", workers=2, progress=False)
    da, db = _digest(tmp_path / "a"), _digest(tmp_path / "b")
    assert da == db and len(da) > 8
    other = SynthConfig(categories=("cup", "shoe"), seed=4, **SMALL)
    generate_dataset(other, tmp_path / "c", workers=1, progress=False)
    dc = _digest(tmp_path / "c")
    shards = [k for k in da if "/cup/" in k or "/shoe/" in k]
    assert all(da[k] != dc[k] for k in shards if not k.startswith("index"))


def test_resume_skips_complete_shards_and_rebuilds_missing_ones(tmp_path, renderer):
    cfg = SynthConfig(categories=("book",), seed=1, **SMALL)
    out = tmp_path / "d"
    r1 = generate_dataset(cfg, out, workers=1, progress=False)
    ref = _digest(out)
    victim = out / "train" / "book" / "book_train-00001-of-00002"
    victim.unlink()
    (victim.parent / (victim.name + ".tmp")).write_bytes(b"half a shard")  # a killed writer's leftover
    r2 = generate_dataset(cfg, out, workers=1, progress=False)
    assert r2["written"] == 1 and r2["skipped"] == r1["shards"] - 1
    assert _digest(out) == ref
    r3 = generate_dataset(cfg, out, workers=1, progress=False)
    assert r3["written"] == 0 and r3["frames"] == 0


@pytest.mark.slow
def test_a_killed_run_resumes_to_identical_bytes(tmp_path, renderer):
    args = ["--categories", "cup", "--videos", "6", "--frames", "16", "--size", "96,128", "--seed", "5",
            "--videos-per-shard", "1", "--workers", "1", "--no-progress"]
    ref = tmp_path / "ref"
    subprocess.run([*CLI, "synth", *args, "--out", str(ref)], check=True)
    for attempt in range(3):  # kill it after its first shard (retry if the machine was too slow to)
        out = tmp_path / f"killed{attempt}"
        proc = subprocess.Popen([*CLI, "synth", *args, "--out", str(out)])
        deadline = time.time() + 120
        while time.time() < deadline and not [
                p for p in (out / "train").rglob("cup_train-*") if not p.name.endswith(".tmp")]:
            time.sleep(0.01)
        proc.kill()
        proc.wait()
        done = [p for p in (out / "train").rglob("cup_train-*") if not p.name.endswith(".tmp")]
        if 0 < len(done) < 6:
            break
    assert 0 < len(done) < 6
    subprocess.run([*CLI, "synth", *args, "--out", str(out)], check=True)
    assert _digest(out) == _digest(ref)


def test_splits_are_instance_disjoint_and_readable(tmp_path, renderer):
    cfg = SynthConfig(categories=("bottle",), seed=2, videos=5, frames=2, size=(48, 64), max_objects=2,
                      max_distractors=0, occluder_prob=0.0)
    out = tmp_path / "s"
    generate_dataset(cfg, out, workers=1, progress=False)
    ids = {}
    for split in ("train", "val", "test"):
        samples = list(read_samples(out / split / "bottle"))
        assert samples, split
        ids[split] = {o.instance_id for s in samples for o in s.objects}
        for s in samples:
            assert s.image.shape == (64, 48, 3) and s.camera.size == (48, 64)
            for o in s.objects:
                assert o.category == "bottle" and o.symmetric and not o.mug
                assert split_of_instance_seed(int(o.instance_id.rsplit(":", 1)[1])) == split
    assert not (ids["train"] & ids["val"]) and not (ids["train"] & ids["test"]) and not (ids["val"] & ids["test"])
    manifest = json.loads((out / "manifest.json").read_text())
    assert SynthConfig.from_json(manifest["config"]) == cfg
    assert manifest["counts"]["train"]["bottle"]["frames"] == 3 * 2
    index = (out / "index" / "bottle_annotations_test").read_text().split()
    assert index == ["bottle/batch-0/4"]


def test_written_ground_truth_round_trips(tmp_path, renderer):
    from catpose.data.synth.generate import render_video_job

    cfg = SynthConfig(categories=("laptop",), seed=0, videos=1, frames=2, size=(64, 64), image_format="png",
                      max_distractors=0, occluder_prob=0.0)
    out = tmp_path / "r"
    generate_dataset(cfg, out, workers=1, progress=False)
    read = sorted(read_samples(out / "train" / "laptop"), key=lambda s: s.frame_id)
    ref = render_video_job(cfg, plan(cfg)[0].videos[0])
    for a, b in zip(read, ref, strict=True):
        assert np.array_equal(a.image, b.image)  # PNG: lossless
        assert a.camera.size == (64, 64)  # square frames: intrinsics on a virtual landscape sensor
        assert np.allclose(a.camera.K, b.camera.K, atol=1e-3)
        assert np.allclose(a.objects[0].keypoints_2d, b.objects[0].keypoints_2d, atol=1e-3)
        assert np.allclose(a.objects[0].scale, b.objects[0].scale, atol=1e-5)
        assert a.objects[0].visibility == pytest.approx(b.objects[0].visibility, abs=1e-6)
        assert np.allclose(a.plane.normal_gl, b.plane.normal_gl, atol=1e-5)
        assert a.sequence_id == b.sequence_id == "laptop/batch-0/0"


def test_a_different_config_in_the_same_folder_is_refused(tmp_path, renderer):
    cfg = SynthConfig(categories=("cup",), videos=1, frames=1, size=(48, 64), max_distractors=0)
    generate_dataset(cfg, tmp_path, workers=1, progress=False)
    other = SynthConfig(categories=("cup",), videos=1, frames=2, size=(48, 64), max_distractors=0)
    with pytest.raises(ValueError, match="frames: 1 there, 2 now"):
        generate_dataset(other, tmp_path, workers=1, progress=False)
    generate_dataset(other, tmp_path, workers=1, progress=False, overwrite=True)
    assert sum(1 for _ in read_samples(tmp_path / "train" / "cup")) == 2


def test_an_older_manifest_without_a_new_option_resumes(tmp_path, renderer):
    """A folder made before an option existed (its manifest lacks the key) resumes with the
    option at its default, and is refused with any other value."""
    cfg = SynthConfig(categories=("cup",), videos=1, frames=1, size=(48, 64), max_distractors=0)
    generate_dataset(cfg, tmp_path, workers=1, progress=False)
    path = tmp_path / "manifest.json"
    manifest = json.loads(path.read_text())
    del manifest["config"]["plain_surfaces"]
    path.write_text(json.dumps(manifest))
    assert generate_dataset(cfg, tmp_path, workers=1, progress=False)["written"] == 0
    with pytest.raises(ValueError, match="plain_surfaces: 0.0 there, 0.5 now"):
        generate_dataset(dataclasses.replace(cfg, plain_surfaces=0.5), tmp_path, workers=1, progress=False)


def test_split_counts():
    assert split_counts(10, (0.8, 0.1, 0.1)) == {"train": 8, "val": 1, "test": 1}
    assert split_counts(3, (0.8, 0.1, 0.1)) == {"train": 1, "val": 1, "test": 1}
    assert split_counts(2, (0.8, 0.1, 0.1)) == {"train": 2, "val": 0, "test": 0}
    assert split_counts(1, (0.8, 0.1, 0.1))["train"] == 1
    for n in range(1, 40):
        c = split_counts(n, (0.7, 0.2, 0.1))
        assert sum(c.values()) == n and c["train"] >= 1


def test_plan_covers_every_video_once():
    cfg = SynthConfig(categories=("cup", "chair"), videos=7, videos_per_shard=3)
    jobs = plan(cfg)
    for cat in ("cup", "chair"):
        idx = sorted(v.index for j in jobs if j.category == cat for v in j.videos)
        assert idx == list(range(7))
    names = [j.name for j in jobs]
    assert len(set(names)) == len(names) and "cup_train-00000-of-00002" in names


def test_config_validation():
    with pytest.raises(ValueError, match="categories"):
        SynthConfig(categories=("sofa",))
    with pytest.raises(ValueError, match="size"):
        SynthConfig(size=(4, 4))
    with pytest.raises(ValueError, match="image_format"):
        SynthConfig(image_format="bmp")
    assert os.environ.get("LP_NUM_THREADS")


def test_sequence_shards_hold_whole_videos_in_order(tmp_path, renderer):
    from catpose.data import read_sequences

    cfg = SynthConfig(categories=("camera",), videos=3, frames=3, size=(48, 64), sequences=True,
                      max_distractors=0, videos_per_shard=2)
    generate_dataset(cfg, tmp_path, workers=1, progress=False)
    videos = list(read_sequences(tmp_path / "sequences" / "train"))
    assert len(videos) == 1 and [s.frame_id for s in videos[0]] == [0, 1, 2]
    frames = {(s.sequence_id, s.frame_id): s for s in read_samples(tmp_path / "train")}
    for s in videos[0]:
        assert np.array_equal(frames[(s.sequence_id, s.frame_id)].image, s.image)


def test_config_limits():
    with pytest.raises(ValueError, match="occluder_prob"):
        SynthConfig(occluder_prob=1.5)
    with pytest.raises(ValueError, match="at most 8"):
        SynthConfig(max_objects=9)

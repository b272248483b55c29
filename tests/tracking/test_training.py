"""Cue-network training: prior simulation, prior cues, tracking targets, the NLL, a training step."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from catpose.config import DataConfig, ModelConfig, TrainConfig
from catpose.data.fixtures import make_fixture_sequence
from catpose.tracking.cues import CueConfig, render_cues
from catpose.tracking.network import CueNet, TrackNetConfig
from catpose.tracking.training import (
    PriorConfig,
    TrackExperimentConfig,
    TrackingDataset,
    TrackTrainConfig,
    batch_cues,
    gaussian_nll,
    heatmap_corner_points,
    make_track_optimizer,
    render_prior_cues,
    simulate_priors,
    track_config_from_dict,
    track_loss,
    tracking_targets,
)


def _cuboid(cx=40.0, cy=30.0, w=20.0, h=10.0) -> np.ndarray:
    kp = np.zeros((9, 2))
    kp[0] = cx, cy
    signs = np.array([[-1, -1], [-1, 1], [1, -1], [1, 1]] * 2, float)
    kp[1:] = [cx, cy] + signs * [w / 2, h / 2]
    return kp


def test_prior_rates_are_honoured_over_many_draws():
    cfg = PriorConfig(jitter_center=0.05, drop_center=0.2, fp_center=0.1,
                      jitter_corner=0.03, drop_corner=0.1, fp_corner=0.05)
    rng = np.random.default_rng(0)
    gt = _cuboid()[None]
    n = 6000
    kept = fp = 0
    corner_drops, centre_dx, centre_dy = [], [], []
    for _ in range(n):
        p = simulate_priors(gt, cfg, rng)
        real = ~p.false_positive
        kept += int(real.sum())
        fp += int(p.false_positive.sum())
        if real.any():
            i = int(np.flatnonzero(real)[0])
            corner_drops.append(~p.keep[i, 1:])
            assert p.keep[i, 0]  # the centre keypoint is always drawn
            centre_dx.append(p.keypoints[i, 0, 0] - gt[0, 0, 0])
            centre_dy.append(p.keypoints[i, 0, 1] - gt[0, 0, 1])
    assert abs(1 - kept / n - 0.2) < 0.02  # drop_center
    assert abs(fp / kept - 0.1) < 0.015  # fp_center (per kept prior)
    assert abs(np.mean(corner_drops) - 0.1) < 0.01  # drop_corner
    assert abs(np.std(centre_dx) - 0.05 * 20) < 0.05  # jitter_center · w
    assert abs(np.std(centre_dy) - 0.05 * 10) < 0.03  # jitter_center · h


def test_corner_jitter_and_false_corners():
    rng = np.random.default_rng(1)
    gt = _cuboid()[None]
    s = np.sqrt(20 * 10)
    p = [simulate_priors(gt, PriorConfig(0, 0, 0, 0.03, 0, 0), rng) for _ in range(3000)]
    rel = np.array([q.keypoints[0, 1:] - q.keypoints[0, :1] - (gt[0, 1:] - gt[0, :1]) for q in p])
    assert abs(rel.std() - 0.03 * s) < 0.03
    # every corner false: all land inside the box grown by 25 %
    q = [simulate_priors(gt, PriorConfig(0, 0, 0, 0, 0, 1.0), rng) for _ in range(500)]
    pts = np.concatenate([x.keypoints[0, 1:] for x in q])
    assert np.all(np.abs(pts - [40, 30]) <= [12.5 + 1e-9, 6.25 + 1e-9])
    assert pts[:, 0].std() > 5  # spread over the box, not the true corners
    with pytest.raises(ValueError, match="priors.drop_center"):
        PriorConfig(drop_center=1.5)


@pytest.mark.parametrize("cfg", [CueConfig(), CueConfig(cue_set="centerposetrack"),
                                 CueConfig(prev_image=True, fields=False)])
def test_prior_cues_equal_render_cues_without_drops(cfg):
    kp = torch.from_numpy(np.stack([_cuboid(), _cuboid(20, 40, 12, 16)])[None]).float()
    keep = torch.ones(1, 2, 9, dtype=torch.bool)
    prev = torch.randn(1, 3, 64, 64)
    a = render_prior_cues(kp, keep, (64, 64), cfg, prev)
    b = render_cues(kp, None, (64, 64), cfg, prev_image=prev)
    assert torch.allclose(a, b, atol=1e-6)


def test_dropped_corner_draws_no_heatmap_and_no_field():
    cfg = CueConfig()
    kp = torch.from_numpy(_cuboid()[None, None]).float()
    keep = torch.ones(1, 1, 9, dtype=torch.bool)
    keep[0, 0, 3] = False
    cues = render_prior_cues(kp, keep, (64, 64), cfg)
    full = render_prior_cues(kp, torch.ones_like(keep), (64, 64), cfg)
    assert cues[0, 3].abs().max() == 0  # heatmap of corner 3
    assert cues[0, 9 + 2 * 2: 9 + 2 * 3].abs().max() == 0  # field of corner 3 (u3, v3)
    assert full[0, 3].max() > 0.5 and full[0, 9 + 4: 9 + 6].abs().max() > 0.5
    others = [c for c in range(25) if c not in (3, 13, 14)]
    assert torch.allclose(cues[0, others], full[0, others])
    # an object with nothing kept is absent
    none = render_prior_cues(kp, torch.zeros_like(keep), (64, 64), cfg)
    assert none.abs().max() == 0


def test_gaussian_nll():
    err = torch.tensor([[[2.0, 0.5]]])
    mask = torch.tensor([[[1.0, 0.0]]])
    lv = torch.zeros(1, 1, 2, requires_grad=True)
    val = gaussian_nll(err, lv, mask)
    assert float(val.detach()) == pytest.approx(0.5 * (4.0 + 0.0), rel=1e-3)  # masked: only the first
    # minimised at log(err²)
    grid = torch.linspace(-3, 5, 801)
    vals = [float(gaussian_nll(err[..., :1], torch.full((1, 1, 1), g), mask[..., :1])) for g in grid]
    assert float(grid[int(np.argmin(vals))]) == pytest.approx(np.log(4.0), abs=0.02)
    # the error is detached: no gradient flows into the estimate
    e = torch.tensor([[[1.0]]], requires_grad=True)
    v = torch.zeros(1, 1, 1, requires_grad=True)
    gaussian_nll(e, v, torch.ones(1, 1, 1)).backward()
    assert e.grad is None and float(v.grad) == pytest.approx(0.5 * (1 - 1.0))


def test_heatmap_corner_points_find_the_local_peak():
    hm = torch.full((1, 8, 10, 12), -5.0)
    hm[0, 2, 4, 7] = 3.0  # corner 3's peak at cell (x=7, y=4)
    hm[0, 2, 9, 0] = 9.0  # a stronger peak far away is outside the window
    off = torch.zeros(1, 2, 10, 12)
    off[0, :, 4, 7] = torch.tensor([0.25, 0.5])
    gt = torch.full((1, 1, 8, 2), 5.0)
    gt[0, 0, 2] = torch.tensor([6.4, 5.2])
    pts = heatmap_corner_points(hm, off, gt, window=2)
    assert pts.shape == (1, 1, 8, 2)
    assert torch.allclose(pts[0, 0, 2], torch.tensor([7.25, 4.5]))


def _cfg(**track) -> TrackExperimentConfig:
    model = ModelConfig(categories=("cup", "bottle", "shoe"), backbone="resnet18", max_stride=16, neck="fpn",
                        deform=False, neck_channels=32, head_conv=32, gru=False, input_size=(64, 64))
    return TrackExperimentConfig(
        model=model, data=DataConfig(symmetry_variants=2, max_objects=4, flip=0.5),
        tracknet=TrackNetConfig(cue_channels=(8, 16, 16), transformer_depth=1, transformer_heads=2),
        track=TrackTrainConfig(**track), train=TrainConfig(optimizer="adamw", lr=1e-3),
    )


def test_tracking_targets_point_to_the_previous_centre():
    video = make_fixture_sequence(4, 2, seed=3, size=(64, 64))
    cfg = _cfg(gap_min=2, gap_max=2)
    ds = TrackingDataset([video], cfg, train=False)
    item = ds[1]  # frame 2, prior from frame 0
    cur, prev = video[2], video[0]
    m = item["tracking_mask"] > 0
    assert int(m.sum()) >= 1
    w = 16
    for k in torch.nonzero(m).flatten():
        ind = int(item["ind"][k])
        c = torch.tensor([ind % w, ind // w]) + item["reg"][k]
        target = c + item["tracking"][k]
        prev_centres = [torch.tensor((o.keypoints_2d[1:].min(0) + o.keypoints_2d[1:].max(0)) / 2 / 4) for o in prev.objects]
        assert min(float((target - p).norm()) for p in prev_centres) < 1e-4
    # direct call: a current object missing from the previous frame gets no target
    empty = dataclasses.replace(prev, objects=())
    t = tracking_targets(cur, empty, {k: v.numpy() for k, v in item.items()})
    assert t["tracking_mask"].sum() == 0


def test_training_step_runs_and_loss_decreases():
    torch.manual_seed(0)
    video = make_fixture_sequence(5, 2, seed=1, size=(64, 64))
    cfg = _cfg()
    ds = TrackingDataset([video], cfg, train=False)
    batch = torch.utils.data.default_collate([ds[i] for i in range(2)])
    net = CueNet(cfg.model, cfg.tracknet).train()
    opt = make_track_optimizer(cfg, net)
    cues = batch_cues(batch, cfg.tracknet.cues, (64, 64))
    assert cues.shape == (2, 25, 64, 64)
    losses = []
    for _ in range(5):
        out = net(batch["image"], cues)
        loss, terms = track_loss(out, batch, cfg.train.loss_weights, cfg.track)
        assert {"hm", "hps", "tracking", "tracking_hp", "nll_hps", "nll_hm_hp", "nll_scale"} <= set(terms)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(float(loss.detach()))
    assert np.isfinite(losses).all()
    assert losses[-1] < 0.97 * losses[0] and (np.diff(losses) < 0).sum() >= 3, losses


def test_config_from_dict_validates_and_merges_the_warm_start_model(tmp_path):
    from catpose.config import ExperimentConfig
    from catpose.models.centerpose import build_model
    from catpose.models.checkpoint import save_checkpoint

    base = _cfg().model
    ckpt = save_checkpoint(tmp_path / "sf.pt", build_model(base), ExperimentConfig(model=base))
    cfg = track_config_from_dict({"tracknet": {"init_from": str(ckpt), "cues": {"cue_set": "centerposetrack"}},
                                  "model": {"freeze_at": 16}})
    assert cfg.model.categories == base.categories and cfg.model.freeze_at == 16
    assert cfg.tracknet.cues.num_channels == 12
    with pytest.raises(ValueError, match="did you mean 'fusion_depth'"):
        track_config_from_dict({"tracknet": {"fusion_dept": 1}})
    with pytest.raises(ValueError, match="priors.fp_corner"):
        track_config_from_dict({"priors": {"fp_corner": -0.1}})
    with pytest.raises(ValueError, match="cue_set"):
        track_config_from_dict({"tracknet": {"cues": {"cue_set": "mine"}}})


@pytest.mark.slow
def test_train_track_run_folder_resume_and_loading(tmp_path, monkeypatch):
    from catpose.tracking import training
    from catpose.tracking.network import load_cue_model

    videos = [make_fixture_sequence(4, 1, seed=s, size=(64, 64)) for s in range(2)]
    monkeypatch.setattr(training, "load_videos", lambda patterns, max_videos=0: videos)
    from catpose.config import ExperimentConfig
    from catpose.models.centerpose import build_model
    from catpose.models.checkpoint import save_checkpoint

    cfg = _cfg(estimator_share=1.0, estimator_threshold=0.01)  # every prior from the estimator
    sf = save_checkpoint(tmp_path / "sf.pt", build_model(cfg.model), ExperimentConfig(model=cfg.model))
    cfg = dataclasses.replace(
        cfg, name="t", data=dataclasses.replace(cfg.data, train=("x",), val=("y",), workers=0),
        tracknet=dataclasses.replace(cfg.tracknet, init_from=str(sf)),
        train=dataclasses.replace(cfg.train, batch_size=2, max_steps=2, run_root=str(tmp_path), log_every=1),
    )
    res = training.train_track(cfg, progress=False)
    assert res.steps == 2 and res.val_loss is not None and np.isfinite(res.val_loss)
    assert {"config.yaml", "last.pt", "model.pt", "train_log.csv"} <= {p.name for p in res.run_dir.iterdir()}
    assert load_cue_model(res.run_dir / "model.pt").cue_config == cfg.tracknet.cues
    with pytest.raises(ValueError, match="--resume"):
        training.train_track(cfg, progress=False)
    more = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, max_steps=3))
    assert training.train_track(more, resume=True, progress=False).steps == 3


def test_estimator_priors_come_from_its_detections():
    from catpose.tracking.training import estimator_priors

    class Fake(torch.nn.Module):
        def forward(self, x):
            b = x.shape[0]
            hm = torch.full((b, 1, 16, 16), -10.0)
            hm[0, 0, 5, 6] = 5.0  # one detection in image 0 at cell (6, 5)
            hps = torch.zeros(b, 16, 16, 16)
            hps[0, :, 5, 6] = torch.arange(16, dtype=torch.float32) * 0.1
            return {"hm": hm, "hps": hps}

    kp, keep = estimator_priors(Fake(), torch.zeros(2, 3, 64, 64), 0.3, max_priors=3)
    assert kp.shape == (2, 3, 9, 2) and keep.shape == (2, 3, 9)
    assert keep[0, 0].all() and not keep[0, 1:].any() and not keep[1].any()
    corners = (torch.tensor([6.0, 5.0]) + (torch.arange(16) * 0.1).reshape(8, 2)) * 4
    assert torch.allclose(kp[0, 0, 1:], corners, atol=1e-5)
    assert torch.allclose(kp[0, 0, 0], corners.mean(0), atol=1e-5)


def test_sigterm_to_the_process_group_stops_cue_training_gracefully(tmp_path):
    """A kill of the whole group (DataLoader worker included, as ``pkill -f`` does) finishes the
    step and writes last.pt and model.pt, instead of failing on the dead worker."""
    import yaml

    from catpose.data.objectron_records import write_sequence_shard
    from tests.procs import sigterm_group_after

    for k in range(2):
        write_sequence_shard(tmp_path / "v" / f"cup-{k}", [make_fixture_sequence(6, 1, seed=k, size=(64, 64))])
    cfg = _cfg()
    d = {"name": "t", "model": dataclasses.asdict(cfg.model), "tracknet": {"cue_channels": [8, 16, 16],
         "transformer_depth": 1, "transformer_heads": 2},
         "data": {"train": [str(tmp_path / "v")], "workers": 1, "symmetry_variants": 2, "max_objects": 4},
         "train": {"batch_size": 2, "max_steps": 100000, "num_threads": 1, "run_root": str(tmp_path),
                   "log_every": 1, "checkpoint_every_min": 0.0}}
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(d))
    rc, err = sigterm_group_after(["train-track", "--config", str(tmp_path / "c.yaml")], tmp_path / "t" / "train_log.csv")
    assert rc == 0, err
    assert (tmp_path / "t" / "last.pt").exists() and (tmp_path / "t" / "model.pt").exists()

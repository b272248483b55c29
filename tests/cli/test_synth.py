"""`catpose synth` and `catpose synth preview` from the command line; users' meshes."""

from __future__ import annotations

import numpy as np
import pytest

from catpose.cli import main
from catpose.data import read_samples
from catpose.data.synth.user_mesh import load_user_mesh, rotation_to_object_frame


def test_synth_cli_writes_objectron_shards(tmp_path, renderer, capsys):
    out = tmp_path / "ds"
    rc = main(["synth", "--categories", "cup,shoe", "--videos", "3", "--frames", "2", "--size", "48,64",
               "--out", str(out), "--seed", "1", "--workers", "1", "--no-progress"])
    assert rc == 0
    assert "6 shards written" in capsys.readouterr().out
    for split in ("train", "val", "test"):
        for cat in ("cup", "shoe"):
            samples = list(read_samples(out / split / cat))
            assert len(samples) == 2 and all(s.objects[0].category == cat for s in samples)
    rc = main(["synth", "--categories", "cup,shoe", "--videos", "3", "--frames", "2", "--size", "48,64",
               "--out", str(out), "--seed", "1", "--workers", "1", "--no-progress"])
    assert rc == 0 and "0 shards written, 6 already complete" in capsys.readouterr().out


def test_synth_cli_realism_options_reach_the_manifest(tmp_path, renderer, capsys):
    import json

    out = tmp_path / "ds"
    rc = main(["synth", "--categories", "cup", "--videos", "1", "--frames", "1", "--size", "32,32", "--out", str(out),
               "--workers", "1", "--no-progress", "--annotate-distractors", "--clutter", "1", "--shading", "phong",
               "--shadows", "footprint", "--no-camera-effects"])
    assert rc == 0
    cfg = json.loads((out / "manifest.json").read_text())["config"]
    assert (cfg["annotate_distractors"], cfg["max_clutter"], cfg["shading"], cfg["shadows"], cfg["camera_effects"]) == (
        True, 1, "phong", "footprint", False)
    assert main(["synth", "--categories", "cup", "--out", str(out), "--clutter", "99"]) == 2
    assert "max_clutter" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["synth", "--shading", "toon", "--out", str(out)])


def test_synth_cli_bad_input(tmp_path, capsys):
    assert main(["synth", "--categories", "cupp", "--out", str(tmp_path)]) == 2
    assert "did you mean 'cup'" in capsys.readouterr().err
    assert main(["synth", "--categories", "cup"]) == 2
    assert "--out" in capsys.readouterr().err
    assert main(["synth", "--out", str(tmp_path), "--mesh", str(tmp_path / "none.obj"), "--mesh-category", "cup"]) == 2
    assert "no such file" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["synth", "--size", "big", "--out", str(tmp_path)])


def test_preview_writes_a_contact_sheet(tmp_path, renderer, capsys):
    import cv2

    out = tmp_path / "sheet.png"
    assert main(["synth", "preview", "--out", str(out), "--categories", "book,bike", "--per-category", "2",
                 "--size", "48,64"]) == 0
    img = cv2.imread(str(out))
    assert img.shape == (2 * 64, 2 * 48, 3)
    assert "contact sheet" in capsys.readouterr().out


def _box_file(tmp_path, ext):
    import trimesh

    # 2 x 4 x 6 units along the file's x, y, z.
    mesh = trimesh.creation.box(extents=[2.0, 4.0, 6.0])
    path = tmp_path / f"box.{ext}"
    mesh.export(path)
    return path


@pytest.mark.parametrize("ext", ["obj", "ply", "glb"])
def test_user_mesh_axes_and_scale(tmp_path, ext):
    path = _box_file(tmp_path, ext)
    m = load_user_mesh(str(path), "cereal_box", up="z", front="-y", scale=0.05)
    # file z (6) is up, file y (4) is the front-back depth, file x (2) the width.
    assert np.allclose(m.box_scale, [0.1, 0.3, 0.2], atol=1e-6)
    assert m.mesh.bounds[0][1] == pytest.approx(0.0, abs=1e-7)
    R = rotation_to_object_frame("z", "-y")
    assert np.allclose(R @ R.T, np.eye(3)) and np.isclose(np.linalg.det(R), 1.0)
    with pytest.raises(ValueError, match="different axes"):
        rotation_to_object_frame("y", "-y")


def test_user_mesh_in_a_dataset(tmp_path, renderer):
    paths = [_box_file(tmp_path, e) for e in ("obj", "ply", "glb")]
    out = tmp_path / "m"
    args = ["synth", "--categories", "cereal_box", "--videos", "3", "--frames", "1", "--size", "48,64",
            "--out", str(out), "--workers", "1", "--no-progress", "--mesh-category", "cereal_box",
            "--mesh-scale", "0.04"]
    for p in paths:
        args += ["--mesh", str(p)]
    assert main(args) == 0
    ids = {split: {o.instance_id for s in read_samples(out / split / "cereal_box") for o in s.objects}
           for split in ("train", "val", "test")}
    assert all(len(v) == 1 for v in ids.values()) and len(set().union(*ids.values())) == 3
    s = next(iter(read_samples(out / "train" / "cereal_box")))
    assert np.allclose(sorted(s.objects[0].scale), [0.08, 0.16, 0.24], atol=1e-5)


def test_user_cups_with_a_handle_are_mugs(tmp_path):
    import trimesh

    body = trimesh.creation.cylinder(radius=0.04, height=0.1, sections=48)
    handle = trimesh.creation.box(extents=[0.03, 0.05, 0.01])
    handle.apply_translation([0.05, 0.0, 0.0])
    plain, mug = tmp_path / "cup.ply", tmp_path / "mug.ply"
    body.export(plain)
    trimesh.util.concatenate([body, handle]).export(mug)
    a = load_user_mesh(str(plain), "cup", up="z", front="y")
    b = load_user_mesh(str(mug), "cup", up="z", front="y")
    assert a.symmetric and not a.mug
    assert b.mug and not b.symmetric

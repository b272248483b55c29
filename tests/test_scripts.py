"""The shell recipes in scripts/: valid bash, and bad settings refused before any work."""

from __future__ import annotations

import subprocess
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
])
def test_script_refuses_bad_settings(script, env, message, tmp_path):
    import os

    path = next(p for p in SCRIPTS if p.name == script)
    r = subprocess.run(["bash", str(path)], capture_output=True, text=True, timeout=60,
                       env={**os.environ, **env, "CATPOSE": str(tmp_path / "no-catpose")})
    assert r.returncode == 2 and message in r.stderr
    assert not list(tmp_path.iterdir())  # nothing was run or written

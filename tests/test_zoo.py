"""Bundled models by name: ``--weights default`` and ``Predictor.pretrained()`` work offline."""

from __future__ import annotations

import pytest

from catpose import Predictor
from catpose.zoo import DEFAULT_MODEL, bundled_models, resolve_weights


def test_default_resolves_to_a_bundled_model_with_config_and_log():
    path = resolve_weights("default")
    assert path == bundled_models()[DEFAULT_MODEL]
    folder = path.parent
    assert (folder / "config.yaml").is_file()
    assert any(f.suffix in (".csv", ".log") for f in folder.iterdir())


def test_path_passes_through_and_unknown_name_is_a_clear_error(tmp_path):
    f = tmp_path / "w.pt"
    f.write_bytes(b"x")
    assert resolve_weights(str(f)) == f
    with pytest.raises(FileNotFoundError, match="did you mean 'default'"):
        resolve_weights("defualt")


def test_predictor_pretrained_loads_the_default():
    p = Predictor.pretrained()
    assert p.info.categories  # a real model with categories, loaded without any download


def test_cli_start_up_does_not_import_torch():
    """Building the CLI parser (every command's start-up, e.g. ``catpose synth``) stays torch-free:
    resolving ``--weights default`` once pulled torch (1.5 s) into every command."""
    import subprocess
    import sys

    code = "import sys, catpose.cli; catpose.cli.build_parser(); print('torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_the_bundled_decode_yaml_is_what_the_default_decodes_with():
    import yaml

    p = Predictor.pretrained()
    options = yaml.safe_load((resolve_weights("default").parent / "decode.yaml").read_text(encoding="utf-8"))
    assert options, "the default ships its decoding options"
    for key, value in options.items():
        assert getattr(p.decode_cfg, key) == value, key

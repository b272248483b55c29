"""``--weights default`` (and no --weights at all) load the bundled default model offline."""

from __future__ import annotations

import pytest

from catpose.cli import build_parser
from catpose.zoo import DEFAULT_MODEL, resolve_weights


@pytest.mark.parametrize(
    "argv",
    [
        ["predict", "img.png", "--intrinsics", "1,1,0,0", "--out", "o"],
        ["val", "--data", "d", "--out", "o"],
        ["export", "onnx", "--out", "m.onnx"],
        ["track", "clip.mp4", "--out", "o"],
    ],
)
def test_weights_default_everywhere(argv):
    parser = build_parser()
    default = parser.parse_args(argv).weights
    named = parser.parse_args([*argv, "--weights", "default"]).weights
    by_name = parser.parse_args([*argv, "--weights", DEFAULT_MODEL]).weights
    assert default == named == by_name == resolve_weights("default")
    assert default.is_file()


def test_other_weights_are_paths(tmp_path):
    args = build_parser().parse_args(["val", "--data", "d", "--out", "o", "--weights", str(tmp_path / "w.pt")])
    assert args.weights == tmp_path / "w.pt"

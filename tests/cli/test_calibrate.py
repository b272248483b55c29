"""`catpose calibrate-spread`: fits corner-spread factors and writes them as a decode option."""

from __future__ import annotations

import re

import pytest
import yaml

from catpose.cli import main
from catpose.config import DecodeConfig


def test_calibrate_prints_the_table_and_writes_a_decode_option(tiny_checkpoint, cup_shoe_shard, tmp_path, capsys):
    out = tmp_path / "spread.yaml"
    rc = main(["calibrate-spread", "--weights", str(tiny_checkpoint), "--data", str(cup_shoe_shard),
               "--every", "2", "--threshold", "0.0", "--min-count", "1", "--out", str(out)])
    assert rc == 0
    text = capsys.readouterr().out
    assert "on 2 frames of" in text and "(every 2-th frame; threshold 0.0" in text
    assert "| class | matched detections |" in text
    values = yaml.safe_load(out.read_text())
    assert set(values) == {"corner_spread"}
    assert DecodeConfig(**values).corner_spread == values["corner_spread"]  # a valid decode option
    assert out.read_text().startswith("# fitted by catpose calibrate-spread")


@pytest.mark.parametrize("args, match", [
    (["--every", "0"], "--every: expected a positive number"),
    (["--min-count", "0"], "--min-count: expected a positive number"),
    (["--decode", "corner_spread={bike: 9}"], r"corner_spread\.bike: expected a value in"),
])
def test_calibrate_bad_options_are_clear_errors(tiny_checkpoint, cup_shoe_shard, args, match, capsys):
    rc = main(["calibrate-spread", "--weights", str(tiny_checkpoint), "--data", str(cup_shoe_shard), *args])
    assert rc == 2
    assert re.search(match, capsys.readouterr().err)


def test_calibrate_missing_data_is_a_clear_error(tiny_checkpoint, tmp_path, capsys):
    rc = main(["calibrate-spread", "--weights", str(tiny_checkpoint), "--data", str(tmp_path / "nope")])
    assert rc == 2
    err = capsys.readouterr().err
    assert "--data" in err and "no such file or folder" in err

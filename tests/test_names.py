"""The one did-you-mean helper and the messages that use it."""

from __future__ import annotations

import pytest

from catpose.config import config_from_dict
from catpose.names import closest


def test_closest():
    assert closest("backbon", ["backbone", "neck"]) == "backbone"
    assert closest("zzz", ["backbone", "neck"]) is None
    assert closest("cpu", []) is None


def test_suggestions_in_errors():
    with pytest.raises(ValueError, match="did you mean 'backbone'"):
        config_from_dict({"model": {"backbon": "resnet18"}})
    with pytest.raises(ValueError, match="did you mean 'shoe'"):
        config_from_dict({"model": {"categories": ["shoes"]}})

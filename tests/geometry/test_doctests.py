"""Run the ``Example:`` blocks of the geometry modules as tests."""

from __future__ import annotations

import doctest

import pytest

from catpose.geometry import box, camera, iou, metrics


@pytest.mark.parametrize("module", [box, camera, iou, metrics], ids=lambda m: m.__name__)
def test_docstring_examples(module):
    result = doctest.testmod(module, extraglobs={"Box": box.Box}, optionflags=doctest.ELLIPSIS)
    assert result.failed == 0, f"{result.failed} doctest(s) failed in {module.__name__}"

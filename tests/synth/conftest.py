"""Fixtures for the synthetic-data tests: one GL context per test process, small sizes."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("LP_NUM_THREADS", "1")


@pytest.fixture(scope="session")
def renderer():
    from catpose.data.synth.render import RendererUnavailableError, get_renderer

    try:
        return get_renderer()
    except RendererUnavailableError as exc:  # pragma: no cover - EGL is part of the environment
        pytest.skip(str(exc))

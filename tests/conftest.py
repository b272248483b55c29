"""Fixtures shared across the test packages (the data layer's fixture frames, a tiny model and its
checkpoint, the synthetic renderer), so that tests of one command or package sit in the folder
that mirrors it (``tests/cli`` uses all of them).

Test helpers are imported as a package (``from tests.inference.helpers import ...``).
"""

from __future__ import annotations

import os

import pytest

from catpose.data.fixtures import make_fixture_sequence, make_fixture_sequences
from catpose.structures import Sample

os.environ.setdefault("LP_NUM_THREADS", "1")


# ------------------------------------------------------------------ data-layer fixture frames
@pytest.fixture(scope="session")
def sequences() -> list[list[Sample]]:
    """3 videos x 4 frames, 3 objects each (cup/bottle symmetric, mugs in odd seeds), 48x64."""
    return make_fixture_sequences(3, 4, n_objects=3, seed=0)


@pytest.fixture(scope="session")
def frames(sequences) -> list[Sample]:
    return [s for seq in sequences for s in seq]


@pytest.fixture(scope="session")
def cup_sequence() -> list[Sample]:
    """One single-category video (raw form: the category is the directory name), with mugs."""
    return make_fixture_sequence(5, 3, seed=1, categories=["cup"], sequence_id="cup/batch-1/1")


@pytest.fixture(scope="session")
def cup_shoe_shard(tmp_path_factory):
    """A 4-frame Objectron Example shard (cups and shoes, 48x64, PNG) for the CLI tests."""
    from catpose.data import write_example_shard
    from catpose.data.fixtures import make_fixture_samples

    samples = make_fixture_samples(4, 2, seed=0, size=(48, 64), categories=["cup", "shoe"])
    path = tmp_path_factory.mktemp("data") / "cup_test-00000-of-00001"
    assert write_example_shard(path, samples, image_format="png") == 4
    return path


# ------------------------------------------------------------------ a tiny model
@pytest.fixture(scope="session")
def tiny_model():
    """(model, cfg): a random-init tiny CenterPoseNet (96x64 input, 2 categories)."""
    import torch

    from catpose.models.centerpose import build_model
    from tests.inference.helpers import tiny_config

    torch.set_num_threads(1)
    torch.manual_seed(0)
    cfg = tiny_config()
    return build_model(cfg.model).eval(), cfg


@pytest.fixture(scope="session")
def tiny_checkpoint(tmp_path_factory, tiny_model):
    from catpose.models.checkpoint import save_checkpoint

    model, cfg = tiny_model
    path = tmp_path_factory.mktemp("ckpt") / "tiny.pt"
    save_checkpoint(path, model, cfg, step=0)
    return path


# ------------------------------------------------------------------ synthetic renderer
@pytest.fixture(scope="session")
def renderer():
    """One GL context per test process.

    triton (which torch imports lazily, e.g. when a model is first built) segfaults when it is
    first imported in a process that already holds an EGL context, so it is imported before the
    context: the CLI tests build models after rendering in the same process.
    """
    try:
        import triton  # noqa: F401
    except ImportError:
        pass
    from catpose.data.synth.render import RendererUnavailableError, get_renderer

    try:
        return get_renderer()
    except RendererUnavailableError as exc:  # pragma: no cover - EGL is part of the environment
        pytest.skip(str(exc))

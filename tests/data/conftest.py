"""Fixtures for the data-layer tests: small programmatic Samples written in every form."""

from __future__ import annotations

import pytest

from catpose.data.fixtures import make_fixture_sequence, make_fixture_sequences
from catpose.structures import Sample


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

"""The one "did you mean" helper: the closest known name to a mistyped one (standard library only).

Every place that rejects a name (config keys, categories, backbones, strategies, command-line
options) suggests the right one through :func:`closest`, so all suggestions behave alike.

Example:
    >>> closest("disp_heatmaps", ("displacement", "heatmap", "disp_heatmap"))
    'disp_heatmap'
    >>> closest("xyz", ("cup", "shoe")) is None
    True
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable

#: Default similarity cutoff (difflib ratio) below which no name is suggested.
CUTOFF = 0.6


def closest(word: str, known: Iterable[str], cutoff: float = CUTOFF) -> str | None:
    """The known name most similar to ``word`` (difflib ratio ≥ ``cutoff``), or None."""
    match = difflib.get_close_matches(str(word), list(known), n=1, cutoff=cutoff)
    return match[0] if match else None

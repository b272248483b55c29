"""A small bundled example for ``catpose eval`` / ``catpose demo``: ``gt.jsonl`` and ``pred.jsonl``.

Regenerate with ``python -m catpose.evaluation.examples.make_example`` (deterministic).
"""

from __future__ import annotations

from pathlib import Path

#: Folder holding the bundled ``gt.jsonl`` and ``pred.jsonl``.
EXAMPLE_DIR = Path(__file__).resolve().parent
EXAMPLE_GT = EXAMPLE_DIR / "gt.jsonl"
EXAMPLE_PRED = EXAMPLE_DIR / "pred.jsonl"

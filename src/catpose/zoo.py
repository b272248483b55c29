"""Bundled trained models (``catpose/assets/weights/<name>/``), found by name, offline.

Every bundled model is a folder holding ``best.pt`` (weights produced by ``catpose train``), the
``config.yaml`` it was trained with and its training logs. ``"default"`` names
:data:`DEFAULT_MODEL`; any other string that is not a bundled name is taken as a file path.

Example:
    >>> resolve_weights("default").name
    'best.pt'
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from catpose.names import closest

#: The model ``--weights default`` and ``Predictor.pretrained()`` load.
DEFAULT_MODEL = "cpu_nine_lite0"


def weights_root() -> Path:
    """Folder of the bundled model folders."""
    return Path(str(resources.files("catpose") / "assets" / "weights"))


def bundled_models() -> dict[str, Path]:
    """Bundled model name → its ``best.pt`` (only folders that hold one)."""
    root = weights_root()
    if not root.is_dir():
        return {}
    return {d.name: d / "best.pt" for d in sorted(root.iterdir()) if (d / "best.pt").is_file()}


def resolve_weights(spec: str | Path) -> Path:
    """``"default"``, a bundled model name, or a path → the weights file to load.

    Raises:
        FileNotFoundError: a path that does not exist (with a did-you-mean over bundled names), or
            ``"default"`` in an install without the bundled weights.
    """
    text = str(spec)
    models = bundled_models()
    name = DEFAULT_MODEL if text == "default" else text
    if name in models:
        return models[name]
    if text == "default":
        raise FileNotFoundError(
            f"--weights default: the bundled model {DEFAULT_MODEL!r} is missing from {weights_root()}"
        )
    path = Path(text)
    if not path.is_file():
        close = closest(text, ["default", *models])
        hint = f"; did you mean {close!r}?" if close else ""
        raise FileNotFoundError(
            f"--weights {text}: no such file, and not a bundled model{hint} "
            f"(bundled: default, {', '.join(models) or 'none'})"
        )
    return path

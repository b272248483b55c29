"""catpose: category-level 6-DoF object pose estimation and tracking from one RGB camera."""

from __future__ import annotations

__version__ = "0.1.0"

__all__ = ["Predictor", "Tracker", "__version__"]


def __getattr__(name: str):
    # Lazy: importing catpose must not import torch.
    if name == "Predictor":
        from catpose.inference.predictor import Predictor

        return Predictor
    if name == "Tracker":
        from catpose.tracking.tracker import Tracker

        return Tracker
    raise AttributeError(f"module 'catpose' has no attribute {name!r}")

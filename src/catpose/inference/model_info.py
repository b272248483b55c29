"""What the predictor and the ONNX export need to know about a network besides its weights.

Its own module (torch-free) so that :mod:`catpose.inference.predictor` and
:mod:`catpose.inference.onnx` both import it and neither imports the other at module level.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from catpose.heads import OUTPUT_STRIDE
from catpose.structures import class_groups


@dataclass(frozen=True)
class ModelInfo:
    """What the predictor needs to know about a network besides its weights.

    Attributes:
        input_size: network input (W, H) in pixels.
        categories: category name of each centre-heatmap channel.
        mean / std: RGB normalisation ``(img/255 − mean)/std``.
        heads: names of the heads the network outputs.
        output_stride: input pixels per output-map pixel (:data:`catpose.heads.OUTPUT_STRIDE`;
            the one place the predictor learns it from).
    """

    input_size: tuple[int, int]
    categories: tuple[str, ...]
    mean: tuple[float, float, float]
    std: tuple[float, float, float]
    heads: tuple[str, ...]
    output_stride: int = OUTPUT_STRIDE

    @classmethod
    def from_config(cls, cfg) -> ModelInfo:
        """From an ``ExperimentConfig`` (or its ``ModelConfig``)."""
        m = getattr(cfg, "model", cfg)
        return cls(
            input_size=(int(m.input_size[0]), int(m.input_size[1])),
            categories=tuple(m.categories),
            mean=tuple(float(v) for v in m.mean),
            std=tuple(float(v) for v in m.std),
            heads=tuple(m.heads),
            output_stride=int(m.output_stride),
        )

    @property
    def output_size(self) -> tuple[int, int]:
        """(w, h) of the output maps."""
        return self.input_size[0] // self.output_stride, self.input_size[1] // self.output_stride

    @property
    def channel_groups(self) -> tuple[int, ...] | None:
        """Group id of each centre-heatmap channel when sub-classes share a category, else None."""
        cats, groups = class_groups(self.categories)
        return groups if len(cats) < len(groups) else None

    def to_dict(self) -> dict:
        return {
            "input_size": list(self.input_size),
            "categories": list(self.categories),
            "mean": list(self.mean),
            "std": list(self.std),
            "heads": list(self.heads),
            "output_stride": self.output_stride,
        }

    @classmethod
    def from_dict(cls, d: Mapping) -> ModelInfo:
        try:
            return cls(
                input_size=(int(d["input_size"][0]), int(d["input_size"][1])),
                categories=tuple(str(c) for c in d["categories"]),
                mean=tuple(float(v) for v in d["mean"]),
                std=tuple(float(v) for v in d["std"]),
                heads=tuple(str(h) for h in d["heads"]),
                output_stride=int(d.get("output_stride", OUTPUT_STRIDE)),
            )
        except (KeyError, TypeError, IndexError, ValueError) as exc:
            raise ValueError(f"model info: missing or malformed field ({type(exc).__name__}: {exc})") from None

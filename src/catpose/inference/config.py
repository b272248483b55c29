"""Decoding and pose-solving options (one frozen dataclass, validated on creation)."""

from __future__ import annotations

import dataclasses
import difflib
from dataclasses import dataclass
from typing import Any, Literal

KeypointStrategy = Literal["displacement", "heatmap", "disp_heatmap", "distance", "sampling"]
PnPMethod = Literal["iterative", "epnp", "sqpnp"]
DimsMode = Literal["predicted", "lifting"]

KEYPOINT_STRATEGIES: tuple[str, ...] = ("displacement", "heatmap", "disp_heatmap", "distance", "sampling")
PNP_METHODS: tuple[str, ...] = ("iterative", "epnp", "sqpnp")
DIMS_MODES: tuple[str, ...] = ("predicted", "lifting")


@dataclass(frozen=True)
class DecodeConfig:
    """How network outputs become keypoints and poses.

    Attributes:
        max_objects: top-K centre peaks kept per image (after 3x3 max-pool NMS).
        hm_threshold: minimum centre score (sigmoid of ``hm``) of a detection.
        hp_threshold: minimum corner-heatmap score of a heatmap keypoint.
        hp_topk: top-K peaks kept per corner-heatmap channel.
        nms_kernel: max-pool window of the peak NMS (odd).
        strategy: keypoint strategy (see :mod:`catpose.inference.keypoints`).
        box_margin: the 2D box is enlarged by this fraction of its size on each side when deciding
            whether a heatmap keypoint belongs to a detection.
        max_hp_distance: a heatmap keypoint must lie within ``max_hp_distance · max(box w, h)``
            of the displacement keypoint.
        distance_sigma: ``distance`` strategy: σ of the Gaussian distance weight, as a fraction of
            ``max(box w, h)``.
        num_samples: ``sampling`` strategy: number of sampled corner hypotheses.
        sample_window: ``sampling`` strategy: half-size (output px) of the window around each
            displacement keypoint from which the corner-heatmap distribution is sampled.
        seed: ``sampling`` strategy: random seed (decoding is deterministic for a given seed).
        inlier_fraction: ``sampling`` strategy: inlier threshold of the hypothesis scoring, as a
            fraction of ``max(box w, h)`` in image pixels.
        pnp_method: PnP solver (``iterative`` = EPnP init + Levenberg–Marquardt refinement, EPnP
            alone below 6 points; ``epnp``; ``sqpnp``).
        dims_mode: ``predicted`` = cuboid with the ``scale`` head's relative dims;
            ``lifting`` = MobilePose-style EPnP lifting with the dims left free (no dims head).
        min_points: fewer 2D–3D correspondences than this and the detection gets no pose.
    """

    max_objects: int = 100
    hm_threshold: float = 0.3
    hp_threshold: float = 0.1
    hp_topk: int = 100
    nms_kernel: int = 3
    strategy: KeypointStrategy = "disp_heatmap"
    box_margin: float = 0.1
    max_hp_distance: float = 0.5
    distance_sigma: float = 0.1
    num_samples: int = 32
    sample_window: int = 3
    seed: int = 0
    inlier_fraction: float = 0.05
    pnp_method: PnPMethod = "iterative"
    dims_mode: DimsMode = "predicted"
    min_points: int = 4

    def __post_init__(self) -> None:
        _check_choice("strategy", self.strategy, KEYPOINT_STRATEGIES)
        _check_choice("pnp_method", self.pnp_method, PNP_METHODS)
        _check_choice("dims_mode", self.dims_mode, DIMS_MODES)
        for name in ("max_objects", "hp_topk", "num_samples"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"DecodeConfig.{name}: expected >= 1, got {getattr(self, name)}")
        if self.nms_kernel < 1 or self.nms_kernel % 2 == 0:
            raise ValueError(f"DecodeConfig.nms_kernel: expected an odd integer >= 1, got {self.nms_kernel}")
        for name in ("hm_threshold", "hp_threshold"):
            v = getattr(self, name)
            if not 0.0 <= v < 1.0:
                raise ValueError(f"DecodeConfig.{name}: expected a value in [0, 1), got {v}")
        for name in ("box_margin", "max_hp_distance", "distance_sigma", "inlier_fraction"):
            if getattr(self, name) < 0:
                raise ValueError(f"DecodeConfig.{name}: expected >= 0, got {getattr(self, name)}")
        if self.sample_window < 0:
            raise ValueError(f"DecodeConfig.sample_window: expected >= 0, got {self.sample_window}")
        if self.min_points < 4:
            raise ValueError(f"DecodeConfig.min_points: PnP needs at least 4 points, got {self.min_points}")

    def replace(self, **changes: Any) -> DecodeConfig:
        """A copy with some fields changed (unknown names rejected with a suggestion)."""
        return decode_config_from_dict({**dataclasses.asdict(self), **changes})


def decode_config_from_dict(values: dict[str, Any]) -> DecodeConfig:
    """Build a :class:`DecodeConfig` from a plain dict, rejecting unknown keys with a suggestion."""
    known = [f.name for f in dataclasses.fields(DecodeConfig)]
    for key in values:
        if key not in known:
            hint = difflib.get_close_matches(key, known, n=1)
            extra = f"; did you mean {hint[0]!r}?" if hint else f"; known: {', '.join(known)}"
            raise ValueError(f"DecodeConfig: unknown option {key!r}{extra}")
    return DecodeConfig(**values)


def _check_choice(name: str, value: str, choices: tuple[str, ...]) -> None:
    if value not in choices:
        hint = difflib.get_close_matches(str(value), choices, n=1)
        extra = f" (did you mean {hint[0]!r}?)" if hint else ""
        raise ValueError(f"DecodeConfig.{name}: {value!r} is not one of {', '.join(choices)}{extra}")

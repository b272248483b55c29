"""The interface of a cue-conditioned network (what :class:`~catpose.tracking.Tracker` runs
after the first frame when it has one).

A :class:`CueModel` takes the normalised, letterboxed image the single-frame estimator takes and
the cue tensor rendered by :func:`~catpose.tracking.cues.render_cues` from the previous frame's
estimate (both in network-input pixels), and returns the estimator's head dict (``hm``,
``hps``, ``hm_hp``, ``hp_offset``, ``reg``, ``wh``, ``scale`` — decoded by
:func:`catpose.inference.decode.decode` exactly like the estimator's) plus optional heads:

==================  ========  ===============================================================
key                 channels  meaning (output-map pixels, at the detection's centre peak)
==================  ========  ===============================================================
``tracking``        2         offset from the object's centre to its centre in the previous frame
``tracking_hp``     16        offsets from each corner to that corner in the previous frame
``hps_logvar``      16        log-variance of each displacement-keypoint coordinate (px²)
``hm_hp_logvar``    16        log-variance of each heatmap-keypoint coordinate (px²)
``scale_logvar``    3         log-variance of each relative dimension
==================  ========  ===============================================================

The runtime uses ``tracking`` for offset-compensated association, the log-variances as the
measurement noise of the keypoint fusion and of the Kalman filter, and falls back to
:class:`~catpose.tracking.tracker.TrackerConfig`'s defaults for whatever is missing. Without a
cue model the tracker is "single-frame + Kalman" (CenterPoseTrack's baseline).

Because the optional heads, and the estimator heads ``reg``, ``wh``, ``hps``, ``scale``, are
read only at detection centres, a cue model may also offer ``run_sparse(image, cues) -> (maps,
sampler)``: the other heads as dense maps, ``sampler(name, (x, y)) -> (C,) array | None`` for
the sparse ones at one output pixel, and ``sampler.at(name, xy (K, 2)) -> (K, C)`` at several
(what :func:`catpose.inference.decode.decode` takes as ``point_heads``); optionally
``sampler.backbone_features``, the RGB encoder's maps
(:class:`catpose.tracking.network.CueNetModel` does all of it; the tracker uses it unless
``TrackerConfig.sparse_heads`` is False).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import torch

from catpose.inference.model_info import ModelInfo
from catpose.tracking.cues import CueConfig

#: Optional heads a cue model may add to the estimator's, with their channel counts.
OPTIONAL_HEADS = {"tracking": 2, "tracking_hp": 16, "hps_logvar": 16, "hm_hp_logvar": 16, "scale_logvar": 3}


@runtime_checkable
class CueModel(Protocol):
    """A network conditioned on prior-frame cues.

    Attributes:
        info: the :class:`~catpose.inference.predictor.ModelInfo` of its outputs (input size,
            categories, normalisation, heads); must agree with the single-frame estimator's
            input size and categories.
        cue_config: the cue set it was trained with (the tracker renders exactly this).
    """

    info: ModelInfo
    cue_config: CueConfig

    def __call__(self, image: torch.Tensor, cues: torch.Tensor) -> dict[str, torch.Tensor]:
        """Head maps for a batch.

        Args:
            image: (B, 3, H, W) float32, normalised ``(img/255 − mean)/std``, letterboxed to
                ``info.input_size``.
            cues: (B, cue_config.num_channels, H, W) float32 from
                :func:`~catpose.tracking.cues.render_cues`.

        Returns:
            head name → (B, C, H/stride, W/stride) tensor (see the module table).
        """
        ...


def check_cue_model(model: object, estimator_info: ModelInfo) -> None:
    """Raise a clear ValueError unless ``model`` fits :class:`CueModel` and the estimator."""
    if not isinstance(model, CueModel):
        raise ValueError(
            f"Tracker: cue_model must implement catpose.tracking.CueModel (attributes info, cue_config "
            f"and __call__(image, cues)); got {type(model).__name__}"
        )
    info = model.info
    if tuple(info.input_size) != tuple(estimator_info.input_size):
        raise ValueError(
            f"Tracker: the cue model's input size {tuple(info.input_size)} differs from the "
            f"single-frame estimator's {tuple(estimator_info.input_size)}"
        )
    if tuple(info.categories) != tuple(estimator_info.categories):
        raise ValueError(
            f"Tracker: the cue model's categories {list(info.categories)} differ from the "
            f"single-frame estimator's {list(estimator_info.categories)}"
        )
    missing = {"hm", "hps"} - set(info.heads)
    if missing:
        raise ValueError(f"Tracker: the cue model lacks the required heads {sorted(missing)}")

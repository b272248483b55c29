"""Oracle head maps: the network outputs that would reproduce a sample's training targets exactly.

Scattering the sparse targets of :func:`catpose.data.targets.build_targets` into dense maps
gives what a perfect network would output: heatmap logits = inverse sigmoid of the target
heatmaps (clipped to [eps, 1 − eps]), and ``reg``, ``wh``, ``hps``, ``scale`` written at each
object's integer centre, ``hp_offset`` at each supervised corner cell. Decoding these maps must
give back the annotated keypoints; the round-trip test, the decoding/PnP latency benchmark and the
"ground-truth oracle" ablations use them.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import torch

from catpose.heads import HEADS


def maps_from_targets(targets: Mapping[str, np.ndarray], eps: float = 1e-4) -> dict[str, torch.Tensor]:
    """Dense (1, D, h, w) head maps from the targets of one sample.

    Args:
        targets: ``build_targets`` output (``hm`` (C, h, w), ``hm_hp`` (8, h, w), ``ind``, ``mask``,
            ``reg``, ``wh``, ``hps``, ``scale`` (K, ·), ``hp_ind``, ``hp_offset``, ``hp_mask``).
        eps: clip of the heatmaps before the inverse sigmoid.

    Returns:
        ``hm``, ``hm_hp`` (logits) and the regression heads, float32 tensors with batch size 1.
    """
    for key in ("hm", "hm_hp", "ind", "mask", "hps"):
        if key not in targets:
            raise ValueError(f"maps_from_targets: targets have no {key!r}")
    hm = np.asarray(targets["hm"], dtype=np.float64)
    _, h, w = hm.shape

    def logit(p: np.ndarray) -> np.ndarray:
        p = np.clip(p, eps, 1 - eps)
        return np.log(p / (1 - p))

    maps = {"hm": logit(hm), "hm_hp": logit(np.asarray(targets["hm_hp"], dtype=np.float64))}
    maps.update({k: np.zeros((s.channels, h, w)) for k, s in HEADS.items() if s.activation == "none"})
    for k in np.flatnonzero(np.asarray(targets["mask"]) > 0):
        y, x = divmod(int(targets["ind"][k]), w)
        for name in ("reg", "wh", "hps", "scale"):
            if name in targets:
                maps[name][:, y, x] = targets[name][k]
        if "hp_mask" in targets:
            for j in np.flatnonzero(np.asarray(targets["hp_mask"][k]) > 0):
                yy, xx = divmod(int(targets["hp_ind"][k, j]), w)
                maps["hp_offset"][:, yy, xx] = targets["hp_offset"][k, j]
    return {k: torch.as_tensor(v[None], dtype=torch.float32) for k, v in maps.items()}

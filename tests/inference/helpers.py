"""Hand-built head maps and a tiny model config for the inference tests."""

from __future__ import annotations

import numpy as np
import torch

from catpose.heads import HEADS, head_channels

NEG = -12.0  # logit of "nothing here"


def logit(p: float) -> float:
    return float(np.log(p / (1 - p)))


def empty_maps(categories: int = 1, h: int = 32, w: int = 32, heads=("hm", "reg", "wh", "hps", "hm_hp", "hp_offset", "scale")):
    """Head maps with no detection anywhere: (1, D, h, w) float32 tensors."""
    out = {}
    for name in heads:
        fill = NEG if HEADS[name].activation == "sigmoid" else 0.0
        out[name] = torch.full((1, head_channels(name, categories), h, w), fill, dtype=torch.float32)
    return out


def put_object(maps, x: int, y: int, score: float, kps_rel: np.ndarray, *, cat: int = 0,
               reg=(0.0, 0.0), wh=(10.0, 10.0), dims=(1.0, 1.0, 1.0)):
    """Write one object centred at integer (x, y) with corner offsets ``kps_rel`` (8, 2)."""
    maps["hm"][0, cat, y, x] = logit(score)
    if "reg" in maps:
        maps["reg"][0, :, y, x] = torch.tensor(reg)
    if "wh" in maps:
        maps["wh"][0, :, y, x] = torch.tensor(wh)
    maps["hps"][0, :, y, x] = torch.tensor(np.asarray(kps_rel, dtype=np.float32).reshape(16))
    if "scale" in maps:
        maps["scale"][0, :, y, x] = torch.tensor(dims)


def put_corner_peak(maps, corner: int, x: int, y: int, score: float, offset=(0.0, 0.0)):
    """Corner heatmap peak for corner ``corner`` (1..8) at integer (x, y)."""
    maps["hm_hp"][0, corner - 1, y, x] = logit(score)
    maps["hp_offset"][0, :, y, x] = torch.tensor(offset)


def tiny_config(input_size=(96, 64), categories=("cup", "shoe"), **model):
    from catpose.config import config_from_dict

    m = {
        "backbone": "mobilenetv3_small_100", "neck": "fpn", "deform": False, "neck_channels": 32,
        "head_conv": 32, "gru": False, "input_size": list(input_size), "categories": list(categories),
    }
    m.update(model)
    return config_from_dict({"model": m})

"""CenterPose losses, with the min-over-variants rule for symmetric objects.

Which loss each head gets, and its default weight, is the head table's
(:data:`catpose.heads.HEADS`, ``loss`` and ``weight``):

- ``hm``, ``hm_hp``: penalty-reduced focal loss on logits (α = 2, β = 4), normalised by the
  number of positives (peaks equal to 1).
- ``reg``, ``wh``, ``scale``: L1 at the object centres, normalised by the number of masked
  values (``scale`` optionally relative, ``|pred − t| / t``: ``train.scale_loss``); ``hps``:
  the same masked L1 over visible corners; ``hp_offset``: L1 at the visible corners' integer
  cells.
- Symmetric objects: targets come in V rotated variants (see :mod:`catpose.data.targets`).
  For each image the variant with the lowest total of the variant-dependent terms
  (``hm_hp``, ``hps``, ``hp_offset``) is chosen (no gradient through the choice, which equals
  the gradient of the minimum), then the batch losses are computed on the chosen variants.

Weights default to the paper's (all 1, ``wh`` 0.1), the table's ``weight``.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

from catpose.config import LossWeights
from catpose.heads import HEADS, NUM_CORNERS, LossKind

_VARIANT_KEYS = ("hm_hp", "hps", "hps_mask", "hp_ind", "hp_offset", "hp_mask")


def focal_loss(logits: torch.Tensor, gt: torch.Tensor, per_image: bool = False,
               alpha: float = 2.0, beta: float = 4.0) -> torch.Tensor:
    """Penalty-reduced focal loss.

    Args:
        logits: (B, C, h, w) raw outputs.
        gt: (B, C, h, w) Gaussian targets in [0, 1] (peaks exactly 1).
        per_image: return (B,) per-image losses (each normalised by its own positives)
            instead of the batch loss (normalised by all positives).
    """
    logits = logits.float()
    gt = gt.float()
    logp = F.logsigmoid(logits)
    log1mp = F.logsigmoid(-logits)
    p = torch.sigmoid(logits)
    pos = gt.eq(1).float()
    neg = 1.0 - pos
    pos_l = logp * (1 - p).pow(alpha) * pos
    neg_l = log1mp * p.pow(alpha) * (1 - gt).pow(beta) * neg
    dims = (1, 2, 3) if per_image else (0, 1, 2, 3)
    num_pos = pos.sum(dims)
    total = -(pos_l.sum(dims) + neg_l.sum(dims))
    return total / num_pos.clamp(min=1.0)


def gather_feat(feat: torch.Tensor, ind: torch.Tensor) -> torch.Tensor:
    """feat (B, C, h, w), ind (B, N) flat indices → (B, N, C)."""
    B, C = feat.shape[:2]
    flat = feat.reshape(B, C, -1)
    return flat.gather(2, ind.unsqueeze(1).expand(B, C, ind.shape[1])).permute(0, 2, 1)


def masked_l1(pred: torch.Tensor, target: torch.Tensor, mask: torch.Tensor,
              per_image: bool = False) -> torch.Tensor:
    """Σ |pred − target| · mask / (Σ mask + 1e-4); pred/target/mask (B, N, D) (mask broadcast)."""
    mask = mask.expand_as(target).float()
    err = (pred.float() - target).abs() * mask
    dims = (1, 2) if per_image else (0, 1, 2)
    return err.sum(dims) / (mask.sum(dims) + 1e-4)


def _centre_term(out: dict, t: dict, name: str, per_image: bool) -> torch.Tensor:
    """``l1_centre``: L1 of head ``name`` at the object centres."""
    return masked_l1(gather_feat(out[name], t["ind"]), t[name], t["mask"].unsqueeze(-1), per_image)


def relative_l1_centre(out: dict, t: dict, name: str, per_image: bool = False) -> torch.Tensor:
    """L1 of head ``name``'s relative error ``|pred − t| / t`` at the object centres (targets > 0,
    e.g. ``scale``'s dims / height; padding slots, whose targets are 0, are masked out)."""
    target = t[name]
    pred = gather_feat(out[name], t["ind"]).float()
    rel = (pred - target) / target.clamp(min=1e-3)
    return masked_l1(rel, torch.zeros_like(rel), t["mask"].unsqueeze(-1), per_image)


def _centre_visible_term(out: dict, t: dict, name: str, per_image: bool) -> torch.Tensor:
    """``l1_centre_visible``: L1 of head ``name`` at the centres over the in-map corners."""
    return masked_l1(gather_feat(out[name], t["ind"]), t[name], t[name + "_mask"], per_image)


def _corner_term(out: dict, t: dict, name: str, per_image: bool) -> torch.Tensor:
    """``l1_corner``: L1 of head ``name`` at the in-map corners' integer cells."""
    B = t["hp_ind"].shape[0]
    d = HEADS[name].channels
    pred = gather_feat(out[name], t["hp_ind"].reshape(B, -1))  # (B, K*8, d)
    return masked_l1(pred, t[name].reshape(B, -1, d), t["hp_mask"].reshape(B, -1, 1), per_image)


def _focal_term(out: dict, t: dict, name: str, per_image: bool) -> torch.Tensor:
    return focal_loss(out[name], t[name], per_image)


_TERMS = {"focal": _focal_term, "l1_centre": _centre_term,
          "l1_centre_visible": _centre_visible_term, "l1_corner": _corner_term}
_KIND_ORDER: tuple[LossKind, ...] = ("focal", "l1_centre", "l1_centre_visible", "l1_corner")

#: The order of the loss terms (and of their log columns): the centre heads, then the corner
#: heads (whose targets come in variants), each by loss kind, then table order.
TERM_ORDER: tuple[str, ...] = tuple(
    s.name for s in sorted(HEADS.values(), key=lambda s: (s.corner, _KIND_ORDER.index(s.loss)))
)


def head_terms(out: dict, t: dict, per_image: bool = False, scale_loss: str = "l1") -> dict[str, torch.Tensor]:
    """The unweighted loss term of every head ``out`` has, in :data:`TERM_ORDER`
    (``scale_loss="relative"``: the ``scale`` head's by :func:`relative_l1_centre`)."""
    if scale_loss not in ("l1", "relative"):
        raise ValueError(f"scale_loss: expected 'l1' or 'relative', got {scale_loss!r}")
    terms = {}
    for name in TERM_ORDER:
        if name in out:
            term = relative_l1_centre if name == "scale" and scale_loss == "relative" else _TERMS[HEADS[name].loss]
            terms[name] = term(out, t, name, per_image)
    return terms


def variant_totals(out: dict, t: dict, weights: LossWeights) -> torch.Tensor:
    """(B, V) weighted per-image corner loss of every variant (vectorised over V)."""
    B, V, K = t["hps_v"].shape[:3]
    total = torch.zeros(B, V, device=t["hps_v"].device)
    if "hm_hp" in out:
        x = out["hm_hp"].float().unsqueeze(1)  # (B, 1, 8, h, w)
        gt = t["hm_hp_v"].float()  # (B, V, 8, h, w)
        p = torch.sigmoid(x)
        pos = gt.eq(1).float()
        pos_term = F.logsigmoid(x) * (1 - p).pow(2)
        neg_term = F.logsigmoid(-x) * p.pow(2)
        s = (pos_term * pos + neg_term * (1 - gt).pow(4) * (1 - pos)).sum((2, 3, 4))
        total += weights.hm_hp * (-s / pos.sum((2, 3, 4)).clamp(min=1.0))
    if "hps" in out:
        pred = gather_feat(out["hps"], t["ind"]).float().unsqueeze(1)  # (B, 1, K, 2·8)
        m = t["hps_mask_v"]
        total += weights.hps * ((pred - t["hps_v"]).abs() * m).sum((2, 3)) / (m.sum((2, 3)) + 1e-4)
    if "hp_offset" in out:
        pred = gather_feat(out["hp_offset"], t["hp_ind_v"].reshape(B, -1)).float()
        n, d = K * NUM_CORNERS, HEADS["hp_offset"].channels
        pred = pred.reshape(B, V, n, d)
        m = t["hp_mask_v"].reshape(B, V, n, 1)
        err = ((pred - t["hp_offset_v"].reshape(B, V, n, d)).abs() * m).sum((2, 3))
        total += weights.hp_offset * err / (2 * m.sum((2, 3)) + 1e-4)
    return total


def select_variants(out: dict, t: dict, weights: LossWeights) -> tuple[dict, torch.Tensor]:
    """Pick, per image, the variant with the lowest weighted corner loss.

    Returns (targets with the chosen variant in place of the unsuffixed corner keys,
    chosen variant index (B,)).
    """
    with torch.no_grad():
        best = variant_totals(out, t, weights).argmin(dim=1)
    chosen = dict(t)
    ar = torch.arange(best.shape[0], device=best.device)
    for key in _VARIANT_KEYS:
        chosen[key] = t[key + "_v"][ar, best]
    return chosen, best


def centerpose_loss(out: dict[str, torch.Tensor], targets: dict[str, torch.Tensor],
                    weights: LossWeights | None = None, scale_loss: str = "l1") -> tuple[torch.Tensor, dict[str, float]]:
    """Total weighted loss and its terms (floats, for logging).

    Args:
        out: model outputs (heads may be missing: their terms are skipped).
        targets: batched :func:`catpose.data.targets.build_targets` arrays as tensors.
        scale_loss: ``"l1"`` or ``"relative"`` (``train.scale_loss``).
    """
    weights = weights if weights is not None else LossWeights()
    t = targets
    if "hps_v" in t:
        t, _ = select_variants(out, t, weights)
    terms = head_terms(out, t, scale_loss=scale_loss)
    total = sum(getattr(weights, k) * v for k, v in terms.items())
    return total, {k: float(v.detach()) for k, v in terms.items()}

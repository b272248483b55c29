"""The head table: every output head of the network, in one place (standard library only).

One row per head: its name (the output key), channels, the activation the decoder applies, the
loss training applies, the default loss weight, and the convGRU step that feeds it. The config
(``model.heads``, ``train.loss_weights``), the model (:mod:`catpose.models.heads`), the target
builder (:mod:`catpose.data.targets`), the oracle (:mod:`catpose.inference.oracle`), the decoder
(:mod:`catpose.inference.decode`) and the losses (:mod:`catpose.engine.losses`) all read it.
Adding a head means adding its row here, then its target (``data/targets.py``), its loss term
(``engine/losses.py``) and its use in decoding.

Every map is at :data:`OUTPUT_STRIDE` (input pixels per output-map pixel); coordinates in the
descriptions are output-map pixels. Corners are the box keypoints 1..8 (``docs/conventions.md``).

Example:
    >>> HEADS["hps"].channels, HEADS["hps"].loss, HEADS["wh"].weight
    (16, 'l1_centre_visible', 0.1)
    >>> head_channels("hm", num_categories=3)
    3
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

#: Input pixels per output-map pixel of every head (the neck's output stride).
OUTPUT_STRIDE = 4

#: Box corners (keypoints 1..8; keypoint 0 is the centre) that the corner heads describe.
NUM_CORNERS = 8

#: ``channels`` of a head with one channel per model class (the centre heatmap).
PER_CLASS = -1

Activation = Literal["sigmoid", "none"]
#: ``focal``: penalty-reduced focal loss on the heatmap logits; ``l1_centre``: L1 at each
#: object's integer centre; ``l1_centre_visible``: the same over the in-map corners only;
#: ``l1_corner``: L1 at each in-map corner's integer cell; ``gaussian_nll``: Gaussian negative
#: log-likelihood of a paired head's (detached) error (the tracker network's log-variance heads,
#: trained by :mod:`catpose.tracking.training`).
LossKind = Literal["focal", "l1_centre", "l1_centre_visible", "l1_corner", "gaussian_nll"]


@dataclass(frozen=True)
class HeadSpec:
    """One output head.

    Attributes:
        name: output key (``model(x)[name]``), config name (``model.heads``) and loss-weight name
            (``train.loss_weights.<name>``).
        channels: output channels (:data:`PER_CLASS` = one per model class, for ``hm``).
        activation: applied at decoding time (the network returns raw values; ``sigmoid``
            heads are logits).
        loss: the training loss (:data:`LossKind`).
        weight: default weight of its loss term (the paper's).
        gru_step: which convGRU step's hidden state feeds it (0, 1 or 2).
        corner: its targets depend on the corner order, so symmetric objects give them in
            rotated variants (the min-over-variants loss).
        description: meaning and units.
    """

    name: str
    channels: int
    activation: Activation
    loss: LossKind
    weight: float
    gru_step: int
    corner: bool
    description: str


#: The seven CenterPose heads, in convGRU-step order (the order of ``model(x)``'s keys).
HEADS: dict[str, HeadSpec] = {
    s.name: s
    for s in (
        HeadSpec("hm", PER_CLASS, "sigmoid", "focal", 1.0, 0, False,
                 "object centre heatmap, one channel per model class"),
        HeadSpec("wh", 2, "none", "l1_centre", 0.1, 0, False,
                 "2D box (w, h) of the 8 projected corners, output px"),
        HeadSpec("reg", 2, "none", "l1_centre", 1.0, 0, False, "centre sub-pixel offset, output px"),
        HeadSpec("hm_hp", NUM_CORNERS, "sigmoid", "focal", 1.0, 1, True,
                 "corner heatmaps (corners 1..8)"),
        HeadSpec("hp_offset", 2, "none", "l1_corner", 1.0, 1, True,
                 "corner sub-pixel offset (shared by the 8 corners), output px"),
        HeadSpec("hps", 2 * NUM_CORNERS, "none", "l1_centre_visible", 1.0, 1, True,
                 "corner − integer centre [dx1, dy1, ..., dx8, dy8], output px"),
        HeadSpec("scale", 3, "none", "l1_centre", 1.0, 2, False, "relative dims [sx/sy, 1, sz/sy]"),
    )
}  # fmt: skip

#: Every head name, in table order.
ALL_HEADS: tuple[str, ...] = tuple(HEADS)

#: Heads every model must have (the decoder needs the centres and the displacement keypoints).
REQUIRED_HEADS: tuple[str, ...] = ("hm", "hps")


def head_channels(name: str, num_categories: int) -> int:
    """Output channels of head ``name`` for a model with ``num_categories`` centre channels."""
    c = HEADS[name].channels
    return num_categories if c == PER_CLASS else c

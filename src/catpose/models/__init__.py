"""catpose.models: backbones (timm), DLA-up/IDA-up neck, heads, convGRU, CenterPoseNet."""

from catpose.models.backbones import BACKBONES, Backbone, create_backbone
from catpose.models.centerpose import CenterPoseNet, build_model
from catpose.models.checkpoint import (
    CheckpointError,
    average_checkpoints,
    load_checkpoint,
    read_checkpoint,
    save_checkpoint,
)

__all__ = [
    "BACKBONES",
    "Backbone",
    "CenterPoseNet",
    "CheckpointError",
    "average_checkpoints",
    "build_model",
    "create_backbone",
    "load_checkpoint",
    "read_checkpoint",
    "save_checkpoint",
]

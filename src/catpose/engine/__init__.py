"""catpose.engine: losses, the training loop, checkpoints, distributed helpers."""

from catpose.engine.losses import centerpose_loss, focal_loss
from catpose.engine.train import TrainResult, evaluate_model, train

__all__ = ["TrainResult", "centerpose_loss", "evaluate_model", "focal_loss", "train"]

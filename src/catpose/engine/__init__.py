"""catpose.engine: losses, the training loop (split by role: state, logs, optim, hooks, validation,
run folder, training state, training data), distributed helpers."""

from catpose.engine.losses import centerpose_loss, focal_loss
from catpose.engine.state import TrainResult
from catpose.engine.train import train
from catpose.engine.validation import evaluate_model

__all__ = ["TrainResult", "centerpose_loss", "evaluate_model", "focal_loss", "train"]

"""Single-frame inference: decoding, keypoint strategies, PnP / lifting, metric scale, predictor.

- :class:`DecodeConfig` (thresholds, strategy, solver) is the ``decode`` section of the
  experiment config (:mod:`catpose.config`), re-exported here.
- :mod:`~catpose.inference.decode`: head maps → :class:`Detections` (NMS, top-K, gather).
- :mod:`~catpose.inference.keypoints`: the five keypoint strategies → 2D–3D correspondences.
- :mod:`~catpose.inference.pose`: PnP against the height-1 cuboid, keypoint lifting, metric scale.
- :mod:`~catpose.inference.model_info`: :class:`ModelInfo` (input size, classes, heads, stride).
- :mod:`~catpose.inference.predictor`: :class:`Predictor` (image + camera → ObjectPose list).
- :mod:`~catpose.inference.onnx`: ONNX export and the onnxruntime backend.
- :mod:`~catpose.inference.oracle`: head maps that reproduce training targets exactly.
"""

from catpose.config import DecodeConfig
from catpose.inference.decode import Detections, decode
from catpose.inference.model_info import ModelInfo
from catpose.inference.predictor import Predictor

__all__ = ["DecodeConfig", "Detections", "ModelInfo", "Predictor", "decode"]

"""Tracking from an RGB sequence: prior-frame cues, Kalman filtering, world-frame averaging,
association, the runtime.

- :mod:`~catpose.tracking.cues`: a previous estimate rendered as frame-aligned cue images (the
  seed's 9 keypoint heatmaps + 16 affinity fields; CenterPoseTrack's cue set).
- :mod:`~catpose.tracking.kalman`: constant-velocity Kalman filter over the 8 projected corners,
  inverse-variance fusion (keypoints, relative scale over time).
- :mod:`~catpose.tracking.world`: a track's poses averaged in the world frame with the camera's
  pose (static objects; the default smoothing).
- :mod:`~catpose.tracking.tf_buffer`: a ROS bag's TF transforms looked up between frames at a time
  (the camera poses of a bag, ``catpose track --world-frame``).
- :mod:`~catpose.tracking.associate`: greedy / Hungarian association, track life cycle.
- :mod:`~catpose.tracking.model`: the :class:`CueModel` interface of a cue-conditioned network.
- :mod:`~catpose.tracking.tracker`: :class:`Tracker` (frames in, tracked poses out).

Importing the package imports torch (the cues); the runtime is loaded lazily.
"""

from catpose.tracking.associate import AssociationConfig, TrackBook, associate
from catpose.tracking.cues import CueConfig, affinity_fields, keypoint_heatmaps, render_cues
from catpose.tracking.kalman import CornerKalman, KalmanConfig, ScaleFusion, fuse_inverse_variance
from catpose.tracking.model import CueModel
from catpose.tracking.world import WorldBox, WorldFusionConfig

__all__ = [
    "AssociationConfig",
    "CornerKalman",
    "CueConfig",
    "CueModel",
    "KalmanConfig",
    "ScaleFusion",
    "TrackBook",
    "Tracker",
    "TrackerConfig",
    "TrackedPose",
    "WorldBox",
    "WorldFusionConfig",
    "affinity_fields",
    "associate",
    "fuse_inverse_variance",
    "keypoint_heatmaps",
    "render_cues",
]


def __getattr__(name: str):
    if name in ("Tracker", "TrackerConfig", "TrackedPose"):
        from catpose.tracking import tracker

        return getattr(tracker, name)
    raise AttributeError(f"module 'catpose.tracking' has no attribute {name!r}")

"""Tracking from an RGB sequence: prior-frame cues, Kalman filtering, association, the runtime.

- :mod:`~catpose.tracking.cues`: a previous estimate rendered as frame-aligned cue images (the
  seed's 9 keypoint heatmaps + 16 affinity fields; CenterPoseTrack's cue set).
- :mod:`~catpose.tracking.kalman`: constant-velocity Kalman filter over the 8 projected corners,
  inverse-variance fusion (keypoints, relative scale over time).
- :mod:`~catpose.tracking.associate`: greedy / Hungarian association, track life cycle.
- :mod:`~catpose.tracking.model`: the :class:`CueModel` interface of a cue-conditioned network.
- :mod:`~catpose.tracking.tracker`: :class:`Tracker` (frames in, tracked poses out).

Nothing here imports torch at package import time except :mod:`cues` and :mod:`tracker`.
"""

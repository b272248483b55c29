"""Peer models run beside catpose on the same frames and scored by the same evaluator.

:mod:`catpose.baselines.mediapipe`: Google's MediaPipe Objectron (real-trained, two-stage),
run in its own virtual environment through the standalone script ``mediapipe_runner.py``.
"""

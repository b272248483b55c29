"""``catpose track``: 6-DoF pose tracking with integer track ids on videos, frame folders,
Objectron data and ROS bags.

Writes ``OUT/predictions.jsonl`` (the evaluator's prediction format, one line per frame, every
object with an integer ``track_id``), ``OUT/tracks.mp4`` (cuboids and track ids drawn), with
``--rerun`` ``OUT/tracks.rrd`` (a rerun recording of the cuboids and the camera), and for
annotated Objectron input ``OUT/ground_truth.jsonl`` (with each object's ``object_id``), so
``catpose eval`` and the temporal metrics run on the output directly. For a bag input,
``--bag-out`` writes a copy of the bag with the poses as topics (``/catpose/poses``,
``/catpose/markers``, ROS 2 also ``/catpose/detections``; :mod:`catpose.tracking.bag_out`).

Example::

    catpose track clip.mp4 --weights best.pt --intrinsics 520,520,240,320 --out runs/track/a
    catpose track data/trk/sequences/test/cup --weights best.pt --out runs/track/cup
    catpose track run.bag --weights best.pt --image-topic /cam/image_raw --out runs/track/bag
    catpose track run.bag --weights default --out runs/track/bag --bag-out runs/track/run_poses.bag
    catpose track run.bag --weights default --world-frame odom --out runs/track/bag   # camera poses from TF
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import time
from pathlib import Path

import numpy as np

from catpose.cli import CatposeError
from catpose.cli._args import (
    add_decode_arguments,
    add_threads_argument,
    add_weights_argument,
    apply_threads,
    decode_changes,
    threshold_changes,
)

log = logging.getLogger(__name__)


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "track",
        help="track objects and their 6-DoF poses through a video, Objectron sequence or ROS bag",
        description=__doc__.splitlines()[0],
    )
    p.add_argument("source", type=Path,
                   help="a video file, a folder of frames, Objectron data (shard, sequence or folder), "
                        "or a ROS 1 .bag / ROS 2 bag folder / .mcap file")
    add_weights_argument(p, "single-frame estimator (.pt or .onnx)")
    p.add_argument("--cue-weights", type=Path, default=None,
                   help="cue-conditioned network (model.pt of catpose train-track) used after the first frame")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--intrinsics", help="fx,fy,cx,cy in pixels (videos and frame folders; overrides a bag's CameraInfo)")
    p.add_argument("--intrinsics-size", metavar="W,H", help="image size the intrinsics refer to (default: each frame's)")
    p.add_argument("--image-topic", help="bag: sensor_msgs/Image or CompressedImage topic (default: the only one)")
    p.add_argument("--camera-info-topic", help="bag: sensor_msgs/CameraInfo topic (default: the only one)")
    p.add_argument("--world-frame", default=None, metavar="NAME",
                   help="bag: the TF frame the objects stand still in (e.g. odom or map); each image's camera "
                        "pose is read from /tf and /tf_static (its header frame_id in NAME at its stamp) for "
                        "--smoothing world; bags only")
    p.add_argument("--bag-out", type=Path, default=None, metavar="PATH",
                   help="bag input: also write a copy of the bag with the poses as topics (a new .bag "
                        "for a ROS 1 bag, a new bag folder for a ROS 2 bag)")
    p.add_argument("--pose-topic", default="/catpose", metavar="PREFIX",
                   help="--bag-out: prefix of the pose topics (default /catpose: /catpose/poses, "
                        "/catpose/markers, ROS 2 also /catpose/detections)")
    p.add_argument("--object-height", type=float, metavar="H", help="known object height in metres (metric poses)")
    p.add_argument("--no-plane", action="store_true",
                   help="ignore the ground plane of Objectron input (used by default for metric scale and "
                        "decode.upright, as catpose val does)")
    p.add_argument("--smoothing", choices=("world", "kalman", "none"), default=None,
                   help="world (default): each track's metric poses averaged in the world frame with the input's "
                        "camera poses (Objectron camera/extrinsics, a bag's TF with --world-frame; static objects), "
                        "kalman where a frame has none (videos, frame folders, bags without --world-frame); "
                        "kalman: filtered corners + fused scale; none: single-frame poses with ids")
    p.add_argument("--upright-hold", type=int, default=None, metavar="N",
                   help="with decode.upright: frames a track's upright/free choice must be contradicted in a row "
                        "before it changes (default TrackerConfig's, 8; 1 = every frame decides)")
    p.add_argument("--association", choices=("greedy", "hungarian"), default="greedy", help="matching (default greedy)")
    p.add_argument("--max-missed", type=int, default=5, help="frames a track survives unmatched (default 5)")
    p.add_argument("--coasting", action="store_true", help="also output unmatched tracks at their predicted pose")
    add_decode_arguments(p)
    p.add_argument("--backend", choices=("torch", "onnx"), default="torch",
                   help="network runtime: torch (default) or onnx (needed for .onnx weights)")
    p.add_argument("--device", default="cpu", help="cpu or cuda (default cpu)")
    add_threads_argument(p)
    p.add_argument("--max-frames", type=int, default=0, help="per sequence: stop after this many frames (0 = all)")
    p.add_argument("--no-video", action="store_true", help="do not write tracks.mp4")
    p.add_argument("--fps", type=float, default=30.0, help="frame rate of tracks.mp4 (default 30)")
    p.add_argument("--rerun", action="store_true", help="also write tracks.rrd (needs the rerun-sdk package)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


# ---------------------------------------------------------------------------- output writers
def draw_tracks(image_rgb: np.ndarray, tracked) -> np.ndarray:
    """A copy of ``image_rgb`` with every tracked cuboid in its track's colour and ``#id``."""
    from catpose.viz.overlay import draw_cuboid, draw_label, track_color

    out = np.ascontiguousarray(image_rgb).copy()
    for t in tracked:
        kp = np.asarray(t.pose.keypoints_2d, dtype=np.float64)
        out = draw_cuboid(out, kp, track_color(t.track_id), None, draw_indices=False)
        top = kp[np.argmin(kp[:, 1])] if np.isfinite(kp).all() else None
        if top is not None:
            out = draw_label(out, f"#{t.track_id} {t.pose.category}", (top[0], max(10.0, top[1] - 3)),
                             track_color(t.track_id))
    return out


class VideoWriter:
    """H.264 MP4 (PyAV) of RGB frames, written to ``path.tmp`` and renamed when closed."""

    def __init__(self, path: Path, fps: float) -> None:
        self.path, self.fps = path, fps
        self.tmp = path.with_name(path.name + ".tmp")
        self._container = None
        self._stream = None

    def write(self, image_rgb: np.ndarray) -> None:
        import av

        h, w = image_rgb.shape[:2]
        if self._container is None:
            self._container = av.open(str(self.tmp), mode="w", format="mp4")
            from fractions import Fraction

            self._stream = self._container.add_stream("libx264", rate=Fraction(self.fps).limit_denominator(1000))
            self._stream.width, self._stream.height = w + (w % 2), h + (h % 2)
            self._stream.pix_fmt = "yuv420p"
        sw, sh = self._stream.width, self._stream.height
        if (w, h) != (sw, sh):
            import cv2

            image_rgb = cv2.resize(image_rgb, (sw, sh), interpolation=cv2.INTER_LINEAR)
        frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(image_rgb), format="rgb24")
        for packet in self._stream.encode(frame):
            self._container.mux(packet)

    def close(self) -> bool:
        if self._container is None:
            return False
        for packet in self._stream.encode():
            self._container.mux(packet)
        self._container.close()
        os.replace(self.tmp, self.path)
        return True


class RerunWriter:
    """A rerun ``.rrd`` recording: the image, the pinhole camera and the tracked cuboids.

    Entities (OpenCV camera frame, ``ViewCoordinates.RDF``): ``camera`` (pinhole + image),
    ``camera/objects`` (one box per track, labelled ``#id category``), timeline ``frame``
    (and ``sequence`` as a text log when the sequence changes).
    """

    def __init__(self, path: Path) -> None:
        try:
            import rerun as rr
        except ImportError:
            raise CatposeError(
                "--rerun needs the rerun-sdk package (pip install rerun-sdk); it is an optional dependency"
            ) from None
        self.rr = rr
        self.path = path
        self.tmp = path.with_name(path.name + ".tmp")
        self.rec = rr.RecordingStream("catpose_track")
        self.rec.save(str(self.tmp))
        self.rec.log("camera", rr.ViewCoordinates.RDF, static=True)
        self._t = 0

    def log(self, frame, tracked) -> None:
        rr = self.rr
        from scipy.spatial.transform import Rotation

        from catpose.viz.overlay import track_color

        cam = frame.camera
        self.rec.set_time("frame", sequence=self._t)
        self._t += 1
        self.rec.log("camera", rr.Pinhole(focal_length=[cam.fx, cam.fy], principal_point=[cam.cx, cam.cy],
                                          width=cam.width, height=cam.height))
        self.rec.log("camera/image", rr.Image(frame.image))
        if not tracked:
            self.rec.log("camera/objects", rr.Clear(recursive=False))
            return
        centers = [t.pose.translation_cv for t in tracked]
        half = [0.5 * np.asarray(t.pose.scale) for t in tracked]
        quats = [Rotation.from_matrix(t.pose.rotation_cv).as_quat() for t in tracked]  # x, y, z, w
        self.rec.log("camera/objects", rr.Boxes3D(
            centers=centers, half_sizes=half, quaternions=[rr.Quaternion(xyzw=q) for q in quats],
            labels=[f"#{t.track_id} {t.pose.category}" for t in tracked],
            colors=[track_color(t.track_id) for t in tracked], class_ids=[t.track_id for t in tracked]))

    def close(self) -> None:
        self.rec.flush()
        self.rec.disconnect()
        os.replace(self.tmp, self.path)


def _write_jsonl_atomic(path: Path, lines: list[dict]) -> None:
    from catpose.io import atomic_open

    with atomic_open(path, "w") as f:
        for d in lines:
            f.write(json.dumps(d, separators=(",", ":")) + "\n")


def prediction_line(frame, tracked) -> dict:
    """The evaluator's prediction line for one frame, each object with its ``track_id``."""
    from catpose.evaluation.formats import FrameRecord, frame_record_from_poses

    meta = FrameRecord(frame.sequence_id, int(frame.frame_id), (), frame.camera)
    rec = frame_record_from_poses(meta, [t.pose for t in tracked])
    d = rec.to_json()
    for obj, t in zip(d["objects"], tracked, strict=True):
        obj["track_id"] = int(t.track_id)
    return d


def ground_truth_line(sample) -> dict:
    """The evaluator's ground-truth line of an annotated sample, each object with ``object_id``."""
    from catpose.evaluation.formats import frame_record_from_sample

    d = frame_record_from_sample(sample).to_json()
    for obj, a in zip(d["objects"], sample.objects, strict=True):
        obj["object_id"] = int(a.object_id)
    return d


# ---------------------------------------------------------------------------- command
def _intrinsics(args):
    from catpose.cli.predict import parse_intrinsics, parse_pair
    from catpose.tracking.sources import Intrinsics

    if args.intrinsics is None:
        return None
    fx, fy, cx, cy = parse_intrinsics(args.intrinsics)
    return Intrinsics(fx, fy, cx, cy, parse_pair(args.intrinsics_size, "--intrinsics-size"))


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from catpose.inference.predictor import Predictor
    from catpose.tracking.associate import AssociationConfig
    from catpose.tracking.sources import SourceError, iter_source, source_kind
    from catpose.tracking.tracker import Tracker, TrackerConfig

    kind = source_kind(args.source)
    intr = _check_args(args, kind)
    apply_threads(args.threads)
    bag_writer = _bag_writer(args)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rr_writer = RerunWriter(out / "tracks.rrd") if args.rerun else None
    changes = threshold_changes(args.threshold)  # over the checkpoint's decode section
    changes |= decode_changes(args.decode)
    predictor = Predictor.from_checkpoint(args.weights, backend=args.backend, device=args.device,
                                          decode_cfg=changes)
    hold = {} if args.upright_hold is None else {"upright_hold": args.upright_hold}
    smoothing = {} if args.smoothing is None else {"smoothing": args.smoothing}
    cfg = TrackerConfig(
        **smoothing, output_coasting=args.coasting,
        association=AssociationConfig(method=args.association, max_missed=args.max_missed), **hold,
    )
    tracker = Tracker(predictor, cfg, cue_model=args.cue_weights, device=args.device)
    video = None if args.no_video else VideoWriter(out / "tracks.mp4", args.fps)
    preds, gts, seq, n_obj, ids = [], [], None, 0, set()
    poses = _CameraPoses(args.source, kind, args.smoothing, args.world_frame)
    if args.world_frame is not None and args.object_height is None and cfg.smoothing == "world":
        print(f"warning: --world-frame {args.world_frame}: the world average fuses metric poses only, and a bag "
              "has no ground plane: give --object-height H (metres); without it every frame gets the Kalman "
              "output", file=sys.stderr)
    t0 = time.perf_counter()
    frames = iter_source(args.source, intr, image_topic=args.image_topic, info_topic=args.camera_info_topic,
                         max_frames=args.max_frames, world_frame=args.world_frame)
    try:
        for frame in tqdm(frames, desc="track", unit="frame", disable=args.no_progress):
            if frame.sequence_id != seq:
                tracker.reset()
                seq = frame.sequence_id
            plane = None if frame.sample is None or args.no_plane else frame.sample.plane
            T_wc = poses.of(frame)
            try:
                tracked = tracker.update(frame.image, frame.camera, object_height=args.object_height, plane=plane,
                                         T_world_from_cam=T_wc)
            except ValueError as exc:  # e.g. a camera pose that is not a rigid transform
                raise CatposeError(f"{args.source}: sequence {seq!r}, frame {frame.frame_id}: {exc}") from None
            n_obj += len(tracked)
            ids.update((seq, t.track_id) for t in tracked)
            preds.append(prediction_line(frame, tracked))
            if frame.sample is not None:
                gts.append(ground_truth_line(frame.sample))
            if video is not None:
                video.write(draw_tracks(frame.image, tracked))
            if rr_writer is not None:
                rr_writer.log(frame, tracked)
            if bag_writer is not None:
                bag_writer.add(frame, tracked)
    except SourceError as exc:
        raise CatposeError(str(exc)) from None
    finally:
        wrote_video = video.close() if video is not None else False
        if rr_writer is not None:
            rr_writer.close()
    if not preds:
        raise CatposeError(f"{args.source}: no frames")
    poses.finish()
    _write_jsonl_atomic(out / "predictions.jsonl", preds)
    if gts:
        _write_jsonl_atomic(out / "ground_truth.jsonl", gts)
    if bag_writer is not None:
        print(f"poses → {bag_writer.close()} ({bag_writer.prefix}/*)")
    _summary(out, len(preds), n_obj, len(ids), time.perf_counter() - t0, bool(gts), wrote_video,
             rr_writer is not None)
    return 0


class _CameraPoses:
    """Each frame's camera pose for the tracker (``Frame.T_world_from_cam``) and the warnings when
    ``--smoothing world`` has none to use.

    - no ``--world-frame``: with an explicit ``--smoothing world``, one warning at the first frame
      without a pose (naming ``--world-frame`` for a bag);
    - ``--world-frame`` (bags): with world smoothing (the default), one warning at the end when no
      frame got a pose, naming the bag, the world and camera frames and the frames TF knows.
    """

    def __init__(self, source: Path, kind: str, smoothing: str | None, world_frame: str | None) -> None:
        self.source, self.kind, self.smoothing, self.world_frame = source, kind, smoothing, world_frame
        self.posed = 0
        self.camera_frames: set[str] = set()
        self._warned = False

    def of(self, frame) -> np.ndarray | None:
        T = frame.T_world_from_cam
        self.posed += T is not None
        if frame.ros_frame_id:
            self.camera_frames.add(frame.ros_frame_id)
        if T is None and self.smoothing == "world" and self.world_frame is None and not self._warned:
            hint = ("give --world-frame NAME to read them from the bag's TF" if self.kind == "rosbag" else
                    "Objectron data carry them in camera/extrinsics, bags with --world-frame in their TF")
            print(f"warning: --smoothing world: {self.source} has no camera poses ({hint}); those frames "
                  "get the Kalman output", file=sys.stderr)
            self._warned = True
        return T

    def finish(self) -> None:
        if self.world_frame is None or self.posed or self.smoothing not in (None, "world"):
            return
        from catpose.tracking.sources import SourceError, read_bag_tf
        from catpose.tracking.tf_buffer import DEFAULT_TOLERANCE_NS

        try:
            known = ", ".join(read_bag_tf(self.source).frames) or "none"
        except SourceError:  # it was read moments ago; the warning stands without the list
            known = "?"
        cams = ", ".join(repr(c) for c in sorted(self.camera_frames)) or "none (no image header has a frame_id)"
        print(f"warning: --world-frame {self.world_frame}: no frame of {self.source} got a camera pose: TF has "
              f"no transform from the camera frame {cams} to {self.world_frame!r} at the image stamps (not "
              f"connected, or not within {DEFAULT_TOLERANCE_NS / 1e9:g} s of a recorded transform); the frames "
              f"TF knows: {known}; every frame gets the Kalman output", file=sys.stderr)


def _bag_writer(args):
    """The ``--bag-out`` writer (checked before any work), or None."""
    if args.bag_out is None:
        return None
    from catpose.tracking.bag_out import BagOutError, BagPoseWriter
    from catpose.tracking.sources import source_kind

    if source_kind(args.source) != "rosbag":
        raise CatposeError(f"--bag-out: {args.source} is not a ROS bag; poses are written back only into bags")
    try:
        return BagPoseWriter(args.source, args.bag_out, args.pose_topic)
    except BagOutError as exc:
        raise CatposeError(str(exc)) from None


def _check_args(args, kind: str):
    """Validate the options before any work; returns the user's intrinsics or None."""
    if not args.weights.is_file():
        raise FileNotFoundError(f"--weights {args.weights}: no such file")
    if args.cue_weights is not None and not args.cue_weights.is_file():
        raise FileNotFoundError(f"--cue-weights {args.cue_weights}: no such file")
    if args.object_height is not None and not (args.object_height > 0 and np.isfinite(args.object_height)):
        raise CatposeError(f"--object-height: expected a positive number of metres, got {args.object_height}")
    if args.max_missed < 0:
        raise CatposeError(f"--max-missed: expected an integer >= 0, got {args.max_missed}")
    if args.upright_hold is not None and args.upright_hold < 1:
        raise CatposeError(f"--upright-hold: expected an integer >= 1, got {args.upright_hold}")
    if not args.fps > 0:
        raise CatposeError(f"--fps: expected a positive number, got {args.fps}")
    if args.world_frame is not None and kind != "rosbag":
        raise CatposeError(f"--world-frame: {args.source} is not a ROS bag; camera poses are read from TF "
                           f"only in bags (Objectron data carry their own)")
    if args.world_frame is not None and not args.world_frame.strip("/ "):
        raise CatposeError(f"--world-frame: expected a TF frame name such as odom or map, got {args.world_frame!r}")
    intr = _intrinsics(args)
    if kind in ("video", "folder") and intr is None:
        raise CatposeError(
            f"{args.source}: a {kind} carries no camera: --intrinsics fx,fy,cx,cy is required (pixels of "
            f"the frames, or of --intrinsics-size W,H)"
        )
    return intr


def _summary(out: Path, n: int, n_obj: int, n_tracks: int, dt: float, gts: bool, video: bool, rrd: bool) -> None:
    print(f"{n} frames, {n_obj} tracked objects, {n_tracks} tracks "
          f"({n / max(dt, 1e-9):.1f} frames/s) → {out / 'predictions.jsonl'}")
    if gts:
        print(f"ground truth → {out / 'ground_truth.jsonl'}")
    if video:
        print(f"video → {out / 'tracks.mp4'}")
    if rrd:
        print(f"rerun recording → {out / 'tracks.rrd'}")

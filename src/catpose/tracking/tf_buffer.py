"""A small TF buffer (pure numpy): the rigid transforms of a ROS bag's ``/tf`` and ``/tf_static``,
looked up between any two frames at a given time.

Conventions (tf2's):

- an edge is ``parent -> child`` (``header.frame_id`` -> ``child_frame_id``, a leading ``/``
  stripped); its transform ``T_parent_from_child`` maps points in the child frame to the parent
  frame (``p_parent = R p_child + t``), metres;
- quaternions are ``(x, y, z, w)`` (geometry_msgs order), normalised when added;
- a **static** edge is valid at every time (a later static message for the same child replaces
  it; a child with a static edge ignores dynamic ones);
- a **dynamic** edge is interpolated at the query time between its two neighbouring stamps
  (translation linearly, rotation by slerp); outside its recorded span the nearest sample is used
  if within ``tolerance_ns``, else the edge is unavailable at that time. Neighbours with different
  parents are not interpolated across (the nearer one is used).

:meth:`TfBuffer.lookup` chains edges through the tree (up from both frames to their nearest
common ancestor) and returns the (4, 4) ``T_target_from_source``, or None when some edge on the
way is unavailable at that time or the two frames are not connected; a frame TF never mentions is
a :class:`TfUnknownFrameError`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

DEFAULT_TOLERANCE_NS = 100_000_000  # 0.1 s


class TfError(ValueError):
    """Invalid transform data (the message names the frames, the stamp and the problem)."""


class TfUnknownFrameError(LookupError):
    """A frame that no transform mentions (the message lists the known frames)."""


def strip_frame(name: str) -> str:
    """A TF frame id without its leading ``/`` (ROS 1 style ``/odom`` -> ``odom``)."""
    return str(name).lstrip("/")


def quat_to_matrix(q_xyzw: np.ndarray) -> np.ndarray:
    """(3, 3) rotation of a unit quaternion ``(x, y, z, w)``.

    >>> np.allclose(quat_to_matrix(np.array([0.0, 0.0, 0.0, 1.0])), np.eye(3))
    True
    """
    x, y, z, w = np.asarray(q_xyzw, dtype=np.float64)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def slerp(q0: np.ndarray, q1: np.ndarray, u: float) -> np.ndarray:
    """Unit quaternion (4,) a fraction ``u`` in [0, 1] of the shortest arc from ``q0`` to ``q1``
    (both (4,) unit quaternions, any component order as long as it is the same)."""
    q0 = np.asarray(q0, dtype=np.float64)
    q1 = np.asarray(q1, dtype=np.float64)
    if float(np.dot(q0, q1)) < 0.0:  # q and -q are the same rotation: take the short way
        q1 = -q1
    # the angle between them, stable near 0 (unlike arccos of the dot product)
    theta = 2.0 * np.arctan2(np.linalg.norm(q0 - q1), np.linalg.norm(q0 + q1))
    if theta < 1e-9:  # equal to float precision
        return q0 / np.linalg.norm(q0)
    q = (np.sin((1.0 - u) * theta) * q0 + np.sin(u * theta) * q1) / np.sin(theta)
    return q / np.linalg.norm(q)


def rigid(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(4, 4) homogeneous transform of a (3, 3) rotation and a (3,) translation."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def invert_rigid(T: np.ndarray) -> np.ndarray:
    """Inverse of a (4, 4) rigid transform."""
    R, t = T[:3, :3], T[:3, 3]
    return rigid(R.T, -R.T @ t)


@dataclass
class _Timeline:
    """The dynamic samples of one child frame (kept sorted by stamp lazily)."""

    stamps: list[int] = field(default_factory=list)
    parents: list[str] = field(default_factory=list)
    translations: list[np.ndarray] = field(default_factory=list)
    quats: list[np.ndarray] = field(default_factory=list)
    _sorted: bool = True
    _t: np.ndarray | None = None

    def add(self, stamp_ns: int, parent: str, t: np.ndarray, q: np.ndarray) -> None:
        if self.stamps and stamp_ns < self.stamps[-1]:
            self._sorted = False
        self.stamps.append(int(stamp_ns))
        self.parents.append(parent)
        self.translations.append(t)
        self.quats.append(q)
        self._t = None

    def _arrays(self) -> np.ndarray:
        if not self._sorted:
            order = sorted(range(len(self.stamps)), key=self.stamps.__getitem__)  # stable
            self.stamps = [self.stamps[i] for i in order]
            self.parents = [self.parents[i] for i in order]
            self.translations = [self.translations[i] for i in order]
            self.quats = [self.quats[i] for i in order]
            self._sorted = True
        if self._t is None:
            self._t = np.asarray(self.stamps, dtype=np.int64)
        return self._t

    def at(self, stamp_ns: int, tolerance_ns: int) -> tuple[str, np.ndarray] | None:
        """(parent, (4, 4) T_parent_from_child) at ``stamp_ns``, or None outside the span + tolerance."""
        times = self._arrays()
        n = times.size
        i = int(np.searchsorted(times, stamp_ns, side="right"))  # times[i-1] <= stamp < times[i]
        if i == 0:
            return self._sample(0) if times[0] - stamp_ns <= tolerance_ns else None
        a = i - 1
        if times[a] == stamp_ns or i == n:
            return self._sample(a) if stamp_ns - times[a] <= tolerance_ns else None
        b = i
        if self.parents[a] != self.parents[b]:
            return self._sample(a if stamp_ns - times[a] <= times[b] - stamp_ns else b)
        u = float(stamp_ns - times[a]) / float(times[b] - times[a])
        t = (1.0 - u) * self.translations[a] + u * self.translations[b]
        q = slerp(self.quats[a], self.quats[b], u)
        return self.parents[a], rigid(quat_to_matrix(q), t)

    def _sample(self, k: int) -> tuple[str, np.ndarray]:
        return self.parents[k], rigid(quat_to_matrix(self.quats[k]), self.translations[k])


class TfBuffer:
    """Static and dynamic TF edges, looked up between any two frames at a time (ns).

    Args:
        tolerance_ns: how far before the first / after the last stamp of a dynamic edge its
            nearest sample still counts (default 0.1 s).
    """

    def __init__(self, tolerance_ns: int = DEFAULT_TOLERANCE_NS) -> None:
        if tolerance_ns < 0:
            raise ValueError(f"tolerance_ns: expected >= 0, got {tolerance_ns}")
        self.tolerance_ns = int(tolerance_ns)
        self._static: dict[str, tuple[str, np.ndarray]] = {}
        self._dynamic: dict[str, _Timeline] = {}
        self._frames: set[str] = set()

    # ------------------------------------------------------------------ filling
    def add(self, parent: str, child: str, stamp_ns: int, translation, quat_xyzw, static: bool = False) -> None:
        """Add one edge ``parent -> child``: ``translation`` (3,) metres and ``quat_xyzw`` (4,)
        of ``T_parent_from_child`` at ``stamp_ns`` (ignored for a static edge).

        Raises:
            TfError: an empty frame id, a frame as its own parent, a non-finite translation or
                a quaternion that is not finite and non-zero.
        """
        parent, child = strip_frame(parent), strip_frame(child)
        where = f"transform {parent!r} -> {child!r} at stamp {int(stamp_ns)} ns"
        if not parent or not child:
            raise TfError(f"{where}: empty frame id (header.frame_id and child_frame_id must be set)")
        if parent == child:
            raise TfError(f"{where}: a frame cannot be its own parent")
        t = np.asarray(translation, dtype=np.float64).reshape(-1)
        q = np.asarray(quat_xyzw, dtype=np.float64).reshape(-1)
        if t.shape != (3,) or not np.isfinite(t).all():
            raise TfError(f"{where}: translation must be 3 finite numbers, got {t.tolist()}")
        norm = float(np.linalg.norm(q)) if q.shape == (4,) and np.isfinite(q).all() else 0.0
        if norm < 1e-9:
            raise TfError(f"{where}: rotation must be a finite non-zero quaternion (x, y, z, w), got {q.tolist()}")
        q = q / norm
        self._frames.update((parent, child))
        if static:
            self._static[child] = (parent, rigid(quat_to_matrix(q), t))
        else:
            self._dynamic.setdefault(child, _Timeline()).add(int(stamp_ns), parent, t, q)

    def add_message(self, msg, static: bool = False) -> int:
        """Add every ``geometry_msgs/TransformStamped`` of a ``tf2_msgs/TFMessage`` (or ROS 1
        ``tf/tfMessage``) as deserialized by rosbags; returns how many were added."""
        n = 0
        for ts in getattr(msg, "transforms", ()):
            stamp = ts.header.stamp
            sec = getattr(stamp, "sec", getattr(stamp, "secs", 0))
            nsec = getattr(stamp, "nanosec", getattr(stamp, "nsecs", 0))
            tr, rot = ts.transform.translation, ts.transform.rotation
            self.add(ts.header.frame_id, ts.child_frame_id, int(sec) * 1_000_000_000 + int(nsec),
                     (tr.x, tr.y, tr.z), (rot.x, rot.y, rot.z, rot.w), static)
            n += 1
        return n

    # ------------------------------------------------------------------ queries
    @property
    def frames(self) -> list[str]:
        """Every frame id mentioned (as parent or child), sorted."""
        return sorted(self._frames)

    def __contains__(self, frame: str) -> bool:
        return strip_frame(frame) in self._frames

    def __len__(self) -> int:
        return len(self._frames)

    def _edge(self, child: str, stamp_ns: int) -> tuple[str, np.ndarray] | None:
        """(parent, T_parent_from_child) of ``child`` at ``stamp_ns``; None for a root or out of time."""
        if child in self._static:
            return self._static[child]
        tl = self._dynamic.get(child)
        return None if tl is None else tl.at(stamp_ns, self.tolerance_ns)

    def _ancestors(self, frame: str, stamp_ns: int) -> dict[str, np.ndarray]:
        """{ancestor: (4, 4) T_ancestor_from_frame} up the tree from ``frame`` (itself included)."""
        chain = {frame: np.eye(4)}
        T = np.eye(4)
        while (edge := self._edge(frame, stamp_ns)) is not None:
            parent, T_p_from_f = edge
            if parent in chain:  # a loop in the data: stop climbing
                break
            T = T_p_from_f @ T
            chain[parent] = T
            frame = parent
        return chain

    def _check_known(self, frame: str, role: str) -> None:
        if frame not in self._frames:
            known = ", ".join(self.frames) or "none"
            raise TfUnknownFrameError(f"{role} frame {frame!r} is not in TF; the frames TF knows: {known}")

    def lookup(self, target: str, source: str, stamp_ns: int) -> np.ndarray | None:
        """(4, 4) ``T_target_from_source`` (``p_target = T @ p_source``) at ``stamp_ns``, or None
        when the frames are not connected at that time.

        Raises:
            TfUnknownFrameError: ``target`` or ``source`` is not mentioned by any transform.
        """
        target, source = strip_frame(target), strip_frame(source)
        self._check_known(target, "target")
        self._check_known(source, "source")
        if target == source:
            return np.eye(4)
        up = self._ancestors(source, stamp_ns)  # T_ancestor_from_source
        frame, T_f_from_target = target, np.eye(4)
        seen = {target}
        while True:
            if frame in up:
                return invert_rigid(T_f_from_target) @ up[frame]
            edge = self._edge(frame, stamp_ns)
            if edge is None or edge[0] in seen:
                return None
            parent, T_p_from_f = edge
            T_f_from_target = T_p_from_f @ T_f_from_target
            frame = parent
            seen.add(frame)


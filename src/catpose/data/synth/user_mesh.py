"""Users' meshes (OBJ / GLB / PLY via trimesh) as synthetic instances of a category."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from catpose.data.synth.primitives import Mesh
from catpose.data.synth.shapes import ObjectModel
from catpose.structures import CATEGORIES, MUG_CATEGORY, SYMMETRIC_CATEGORIES

_AXES = {"x": 0, "y": 1, "z": 2}


def axis_vector(name: str) -> np.ndarray:
    """``"y"``, ``"-z"``, ``"+x"`` ... → unit vector (3,)."""
    s = name.strip().lower()
    sign = -1.0 if s.startswith("-") else 1.0
    s = s.lstrip("+-")
    if s not in _AXES:
        raise ValueError(f"axis: expected one of x, y, z, -x, -y, -z; got {name!r}")
    v = np.zeros(3)
    v[_AXES[s]] = sign
    return v


def rotation_to_object_frame(up: str, front: str) -> np.ndarray:
    """(3, 3) R mapping the file's ``up`` axis to +y and its ``front`` axis to +z."""
    u, f = axis_vector(up), axis_vector(front)
    if abs(np.dot(u, f)) > 0.5:
        raise ValueError(f"up ({up}) and front ({front}) must be different axes")
    x = np.cross(u, f)
    return np.stack([x, u, f])  # rows: new x, y, z expressed in file coordinates


@functools.lru_cache(maxsize=16)
def load_user_mesh(path: str, category: str, up: str = "y", front: str = "z", scale: float = 1.0,
                   instance: int = 0) -> ObjectModel:
    """Load a mesh file as an :class:`ObjectModel` (+y up, +z front, resting on y = 0, centred).

    Args:
        path: .obj / .glb / .gltf / .ply / .stl / .off file.
        category: the category it represents (decides symmetry: bottle/cup are symmetric).
        up, front: the file's axes that become the object's +y and +z.
        scale: metres per file unit.
    """
    import trimesh

    if category not in CATEGORIES:
        raise ValueError(f"--mesh-category: unknown {category!r}; expected one of {', '.join(CATEGORIES)}")
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"--mesh: no such file: {p}")
    try:
        tm = trimesh.load(str(p), force="mesh", process=False)
    except Exception as exc:
        raise ValueError(f"{p}: trimesh could not read it as a mesh ({type(exc).__name__}: {exc})") from exc
    if not isinstance(tm, trimesh.Trimesh) or len(tm.faces) == 0:
        raise ValueError(f"{p}: expected a triangle mesh with faces, got {type(tm).__name__}")
    if not np.isfinite(scale) or scale <= 0:
        raise ValueError(f"--mesh-scale: expected a positive number, got {scale}")
    R = rotation_to_object_frame(up, front)
    pos = np.asarray(tm.vertices, dtype=np.float64) @ R.T * float(scale)
    lo, hi = pos.min(0), pos.max(0)
    pos -= np.array([(lo[0] + hi[0]) / 2, lo[1], (lo[2] + hi[2]) / 2])
    ext = hi - lo
    if np.any(ext <= 0) or np.max(ext) > 20:
        raise ValueError(f"{p}: mesh extent {np.round(ext, 4).tolist()} m after --mesh-scale {scale}; "
                         "expected a real-sized object (0 < size <= 20 m): set --mesh-scale")
    normals = np.asarray(tm.vertex_normals, dtype=np.float64) @ R.T
    uv = getattr(tm.visual, "uv", None)
    if uv is None or len(uv) != len(pos):
        span = np.maximum(ext[[0, 1]], 1e-9)
        uv = (pos[:, [0, 1]] - [-ext[0] / 2, 0.0]) / span
    mesh = Mesh(pos.astype(np.float32), normals.astype(np.float32), np.asarray(uv, np.float32) % 1.0,
                np.asarray(tm.faces, np.int32), np.zeros(len(pos), np.int32))
    symmetric = category in SYMMETRIC_CATEGORIES and looks_rotationally_symmetric(pos)
    mug = category == MUG_CATEGORY and not symmetric
    return ObjectModel(category, mesh, ("body",), symmetric, mug, variant=f"{p.name}", instance_seed=-1 - instance)


def looks_rotationally_symmetric(positions: np.ndarray, bins: int = 24, tol: float = 1.15) -> bool:
    """Whether the horizontal outline (max radius per azimuth bin about the box's vertical axis)
    is round within ``tol``: a cup mesh with a handle is not (it is a mug)."""
    p = np.asarray(positions, dtype=np.float64)
    lo, hi = p.min(0), p.max(0)
    d = p[:, [0, 2]] - (lo[[0, 2]] + hi[[0, 2]]) / 2
    r = np.hypot(d[:, 0], d[:, 1])
    k = ((np.arctan2(d[:, 1], d[:, 0]) + np.pi) / (2 * np.pi) * bins).astype(int) % bins
    rmax = np.zeros(bins)
    np.maximum.at(rmax, k, r)
    if rmax.min() <= 0:
        return False
    return bool(rmax.max() / rmax.min() < tol)

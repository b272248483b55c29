"""Vectorised mesh primitives for the procedural object families (numpy only).

Every primitive returns a :class:`Mesh` in the caller's frame (metres) with per-vertex normals,
texture coordinates and a material slot. Triangles are not required to have a consistent
winding: the renderer lights both sides.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Mesh:
    """A triangle mesh with per-vertex attributes.

    Attributes:
        positions: (N, 3) float32 vertex positions (metres, in the frame of whoever built it).
        normals: (N, 3) float32 unit normals.
        uvs: (N, 2) float32 texture coordinates in [0, 1].
        faces: (M, 3) int32 vertex indices.
        material: (N,) int32 material slot of each vertex.
    """

    positions: np.ndarray
    normals: np.ndarray
    uvs: np.ndarray
    faces: np.ndarray
    material: np.ndarray

    def __post_init__(self) -> None:
        n = len(self.positions)
        for name, shape in (("positions", (n, 3)), ("normals", (n, 3)), ("uvs", (n, 2)),
                            ("material", (n,))):
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"Mesh.{name}: expected shape {shape}, got {np.shape(getattr(self, name))}")
        if self.faces.ndim != 2 or self.faces.shape[1] != 3:
            raise ValueError(f"Mesh.faces: expected shape (M, 3), got {self.faces.shape}")
        if len(self.faces) and (self.faces.min() < 0 or self.faces.max() >= n):
            raise ValueError(f"Mesh.faces: indices outside [0, {n})")

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(min (3,), max (3,)) of the vertex positions."""
        return self.positions.min(axis=0).astype(np.float64), self.positions.max(axis=0).astype(np.float64)

    def transformed(self, R: np.ndarray, t: np.ndarray | Sequence[float] = (0.0, 0.0, 0.0)) -> Mesh:
        """The mesh after ``x ↦ R x + t`` (R a rotation)."""
        R = np.asarray(R, dtype=np.float64)
        pos = self.positions.astype(np.float64) @ R.T + np.asarray(t, dtype=np.float64)
        nrm = self.normals.astype(np.float64) @ R.T
        return Mesh(pos.astype(np.float32), nrm.astype(np.float32), self.uvs, self.faces, self.material)

    def translated(self, t: Sequence[float]) -> Mesh:
        return Mesh((self.positions + np.asarray(t, dtype=np.float32)).astype(np.float32),
                    self.normals, self.uvs, self.faces, self.material)

    def scaled(self, s: Sequence[float]) -> Mesh:
        """Anisotropic scale (normals are transformed by the inverse transpose)."""
        s = np.asarray(s, dtype=np.float64)
        nrm = self.normals / s
        nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
        return Mesh((self.positions * s).astype(np.float32), nrm.astype(np.float32), self.uvs,
                    self.faces, self.material)

    def with_material(self, slot: int) -> Mesh:
        return Mesh(self.positions, self.normals, self.uvs, self.faces,
                    np.full(len(self.positions), slot, dtype=np.int32))


def make_mesh(positions, faces, uvs, material: int, normals=None) -> Mesh:
    """Build a mesh, computing smooth area-weighted normals when ``normals`` is None."""
    positions = np.asarray(positions, dtype=np.float32).reshape(-1, 3)
    faces = np.asarray(faces, dtype=np.int32).reshape(-1, 3)
    if normals is None:
        normals = vertex_normals(positions, faces)
    return Mesh(
        positions,
        np.asarray(normals, dtype=np.float32).reshape(-1, 3),
        np.asarray(uvs, dtype=np.float32).reshape(-1, 2),
        faces,
        np.full(len(positions), material, dtype=np.int32),
    )


def merge(meshes: Sequence[Mesh]) -> Mesh:
    """Concatenate meshes into one."""
    if not meshes:
        raise ValueError("merge: expected at least one mesh")
    offsets = np.cumsum([0] + [len(m.positions) for m in meshes[:-1]])
    return Mesh(
        np.concatenate([m.positions for m in meshes]).astype(np.float32),
        np.concatenate([m.normals for m in meshes]).astype(np.float32),
        np.concatenate([m.uvs for m in meshes]).astype(np.float32),
        np.concatenate([m.faces + o for m, o in zip(meshes, offsets, strict=True)]).astype(np.int32),
        np.concatenate([m.material for m in meshes]).astype(np.int32),
    )


def vertex_normals(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(N, 3) area-weighted vertex normals of a triangle mesh (zero-area faces add nothing)."""
    p = positions.astype(np.float64)
    fn = np.cross(p[faces[:, 1]] - p[faces[:, 0]], p[faces[:, 2]] - p[faces[:, 0]])
    n = np.zeros_like(p)
    for k in range(3):
        for c in range(3):
            n[:, c] += np.bincount(faces[:, k], weights=fn[:, c], minlength=len(p))
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    fallback = np.array([0.0, 1.0, 0.0])
    return np.where(norm > 1e-12, n / np.maximum(norm, 1e-12), fallback)


def _weld_seam(n: np.ndarray) -> np.ndarray:
    """Average the normals of a grid's first and last column (K, S, 3), where they agree."""
    n = n.copy()
    seam = n[:, 0] + n[:, -1]
    norm = np.linalg.norm(seam, axis=-1, keepdims=True)
    ok = norm[:, 0] > 1e-6
    n[ok, 0] = n[ok, -1] = seam[ok] / norm[ok]
    return n


def grid_faces(rows: int, cols: int, offset: int = 0) -> np.ndarray:
    """(2·(rows−1)·(cols−1), 3) triangles of a rows x cols vertex grid stored row-major."""
    r, c = np.meshgrid(np.arange(rows - 1), np.arange(cols - 1), indexing="ij")
    a = (r * cols + c).ravel() + offset
    b, d, e = a + 1, a + cols, a + cols + 1
    return np.concatenate([np.stack([a, d, b], 1), np.stack([b, d, e], 1)]).astype(np.int32)


def _bevel_samples(half: float, radius: float, n_bevel: int) -> np.ndarray:
    """Sample positions along one axis of a box face: dense in the bevels, sparse inside."""
    inner = half - radius
    t = np.sin(np.linspace(0.0, np.pi / 2, n_bevel + 1))
    lo = -inner - radius * t[::-1]
    hi = inner + radius * t
    return np.unique(np.concatenate([lo, hi]))


def rounded_box(size: Sequence[float], radius: float = 0.0, material: int = 0,
                center: Sequence[float] = (0.0, 0.0, 0.0), n_bevel: int = 3,
                face_materials: Sequence[int] | None = None) -> Mesh:
    """A box of full side lengths ``size`` whose edges are rounded with ``radius``.

    Each of the 6 faces is a grid with its own UV square (u, v ∈ [0, 1]); the bounds are exactly
    ``center ± size / 2``. ``face_materials`` gives one slot per face in the order
    −x, +x, −y, +y, −z, +z (overrides ``material``).
    """
    h = np.asarray(size, dtype=np.float64) / 2.0
    r = float(np.clip(radius, 1e-6, 0.999 * h.min()))
    parts = []
    for axis in range(3):
        a1, a2 = [a for a in range(3) if a != axis]
        s1 = _bevel_samples(h[a1], r, n_bevel)
        s2 = _bevel_samples(h[a2], r, n_bevel)
        g1, g2 = np.meshgrid(s1, s2, indexing="ij")
        for sign in (-1.0, 1.0):
            p = np.zeros(g1.shape + (3,))
            p[..., axis] = sign * h[axis]
            p[..., a1] = g1
            p[..., a2] = g2
            q = np.clip(p, -(h - r), h - r)
            d = p - q
            d /= np.maximum(np.linalg.norm(d, axis=-1, keepdims=True), 1e-12)
            pos = q + r * d
            uv = np.stack([(g1 + h[a1]) / (2 * h[a1]), (g2 + h[a2]) / (2 * h[a2])], -1)
            if sign < 0:
                uv[..., 0] = 1.0 - uv[..., 0]
            faces = grid_faces(*g1.shape)
            slot = material if face_materials is None else face_materials[2 * axis + (sign > 0)]
            parts.append(make_mesh(pos.reshape(-1, 3), faces, uv.reshape(-1, 2), slot,
                                   normals=d.reshape(-1, 3)))
    return merge(parts).translated(center)


def lathe(radii: Sequence[float], heights: Sequence[float], material: int = 0, segments: int = 32,
          angle_offset: float = 0.0) -> Mesh:
    """Surface of revolution about +y of the profile polyline ``(radii[k], heights[k])``.

    Repeat a profile point to make a sharp crease there. u = angle / 2π, v = normalised arc
    length along the profile. A profile point with radius 0 closes the surface on the axis.
    """
    r = np.asarray(radii, dtype=np.float64)
    y = np.asarray(heights, dtype=np.float64)
    if r.shape != y.shape or r.ndim != 1 or len(r) < 2:
        raise ValueError(f"lathe: expected two equal 1-D profiles of >= 2 points, got {r.shape}, {y.shape}")
    theta = angle_offset + np.linspace(0.0, 2 * np.pi, segments + 1)
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(r), np.diff(y)))])
    v = arc / max(arc[-1], 1e-12)
    # x = r sin θ, z = r cos θ  so that θ = 0 faces +z (the object's front).
    pos = np.stack([r[:, None] * np.sin(theta)[None], np.broadcast_to(y[:, None], (len(r), len(theta))),
                    r[:, None] * np.cos(theta)[None]], -1)
    uv = np.stack(np.broadcast_arrays(theta[None] / (2 * np.pi) - angle_offset / (2 * np.pi), v[:, None]), -1)
    faces = grid_faces(len(r), len(theta))
    mesh = make_mesh(pos.reshape(-1, 3), faces, uv.reshape(-1, 2), material)
    # Weld the seam: average normals of the first and last column.
    n = _weld_seam(mesh.normals.reshape(len(r), len(theta), 3))
    return Mesh(mesh.positions, n.reshape(-1, 3).astype(np.float32), mesh.uvs, mesh.faces, mesh.material)


def disc(radius: float, y: float, up: bool = True, material: int = 0, segments: int = 32,
         center_xz: Sequence[float] = (0.0, 0.0)) -> Mesh:
    """A flat horizontal disc at height ``y`` with a flat normal (±y)."""
    theta = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    ring = np.stack([radius * np.sin(theta) + center_xz[0], np.full_like(theta, y),
                     radius * np.cos(theta) + center_xz[1]], -1)
    pos = np.concatenate([[[center_xz[0], y, center_xz[1]]], ring])
    uv = np.concatenate([[[0.5, 0.5]], np.stack([0.5 + 0.5 * np.sin(theta), 0.5 + 0.5 * np.cos(theta)], -1)])
    i = np.arange(segments)
    faces = np.stack([np.zeros(segments, int), 1 + i, 1 + (i + 1) % segments], -1)
    nrm = np.tile([0.0, 1.0 if up else -1.0, 0.0], (len(pos), 1))
    return make_mesh(pos, faces, uv, material, normals=nrm)


def cylinder(radius: float, height: float, material: int = 0, segments: int = 24, y0: float = 0.0,
             caps: bool = True) -> Mesh:
    """A closed cylinder about +y from ``y0`` to ``y0 + height``."""
    parts = [lathe([radius, radius], [y0, y0 + height], material, segments)]
    if caps:
        parts += [disc(radius, y0, False, material, segments), disc(radius, y0 + height, True, material, segments)]
    return merge(parts)


def _frames_along(path: np.ndarray, closed: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tangents and parallel-transported normal/binormal along a polyline (K, 3)."""
    if closed:
        tang = np.roll(path, -1, 0) - np.roll(path, 1, 0)
    else:
        tang = np.gradient(path, axis=0)
    tang /= np.maximum(np.linalg.norm(tang, axis=1, keepdims=True), 1e-12)
    ref = np.array([0.0, 1.0, 0.0]) if abs(tang[0, 1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    normals = np.zeros_like(path)
    n = np.cross(tang[0], ref)
    n /= np.linalg.norm(n)
    for k in range(len(path)):
        n = n - tang[k] * np.dot(n, tang[k])
        n /= max(np.linalg.norm(n), 1e-12)
        normals[k] = n
    return tang, normals, np.cross(tang, normals)


def tube(path: Sequence[Sequence[float]], radius: float | Sequence[float], material: int = 0,
         sides: int = 12, closed: bool = False, caps: bool = True) -> Mesh:
    """A tube of (per-point) ``radius`` swept along the polyline ``path`` (K, 3).

    ``closed=True`` joins the last point to the first (a ring, e.g. a tyre).
    """
    p = np.asarray(path, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) < 2:
        raise ValueError(f"tube: expected a path of shape (K>=2, 3), got {p.shape}")
    rad = np.broadcast_to(np.asarray(radius, dtype=np.float64), (len(p),))
    if closed:
        p = np.concatenate([p, p[:1]])
        rad = np.concatenate([rad, rad[:1]])
    _, nrm, bin_ = _frames_along(p[:-1] if closed else p, closed)
    if closed:
        nrm = np.concatenate([nrm, nrm[:1]])
        bin_ = np.concatenate([bin_, bin_[:1]])
    phi = np.linspace(0.0, 2 * np.pi, sides + 1)
    dirs = np.cos(phi)[None, :, None] * nrm[:, None] + np.sin(phi)[None, :, None] * bin_[:, None]
    pos = p[:, None] + rad[:, None, None] * dirs
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    uv = np.stack(np.broadcast_arrays((arc / max(arc[-1], 1e-12))[:, None], (phi / (2 * np.pi))[None]), -1)
    parts = [make_mesh(pos.reshape(-1, 3), grid_faces(len(p), sides + 1), uv.reshape(-1, 2), material,
                       normals=dirs.reshape(-1, 3))]
    if caps and not closed:
        for end in (0, -1):
            ring = pos[end, :-1]
            verts = np.concatenate([p[end][None], ring])
            i = np.arange(sides)
            faces = np.stack([np.zeros(sides, int), 1 + i, 1 + (i + 1) % sides], -1)
            t = p[-1] - p[-2] if end == -1 else p[0] - p[1]
            t = t / max(np.linalg.norm(t), 1e-12)
            uvc = np.full((len(verts), 2), 0.5)
            parts.append(make_mesh(verts, faces, uvc, material, normals=np.tile(t, (len(verts), 1))))
    return merge(parts)


def segment(a: Sequence[float], b: Sequence[float], radius: float, material: int = 0, sides: int = 10) -> Mesh:
    """A straight capped cylinder from point ``a`` to point ``b``."""
    return tube([a, b], radius, material, sides)


def torus(major: float, minor: float, material: int = 0, segments: int = 32, sides: int = 12) -> Mesh:
    """A torus in the y-z plane (axis along x), centred at the origin (e.g. a bike tyre)."""
    t = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    path = np.stack([np.zeros_like(t), major * np.sin(t), major * np.cos(t)], -1)
    return tube(path, minor, material, sides, closed=True)


def loft(rings: np.ndarray, material: int = 0, close_ends: bool = True) -> Mesh:
    """A surface through K closed rings of S points each (``rings``: (K, S, 3)).

    u runs along the rings' order, v around; with ``close_ends`` each end ring is fanned to its
    centroid.
    """
    rings = np.asarray(rings, dtype=np.float64)
    k, s, _ = rings.shape
    ring_closed = np.concatenate([rings, rings[:, :1]], axis=1)
    uv = np.stack(np.broadcast_arrays(np.linspace(0, 1, k)[:, None], np.linspace(0, 1, s + 1)[None]), -1)
    parts = [make_mesh(ring_closed.reshape(-1, 3), grid_faces(k, s + 1), uv.reshape(-1, 2), material)]
    base = parts[0]
    n = _weld_seam(base.normals.reshape(k, s + 1, 3))
    parts[0] = Mesh(base.positions, n.reshape(-1, 3).astype(np.float32), base.uvs, base.faces, base.material)
    if close_ends:
        for idx in (0, k - 1):
            ring = rings[idx]
            c = ring.mean(axis=0)
            verts = np.concatenate([c[None], ring])
            i = np.arange(s)
            faces = np.stack([np.zeros(s, int), 1 + i, 1 + (i + 1) % s], -1)
            parts.append(make_mesh(verts, faces, np.full((s + 1, 2), 0.5), material))
    return merge(parts)


def sphere(radius: float, material: int = 0, segments: int = 24, rings: int = 12,
           squash: float = 1.0) -> Mesh:
    """A sphere (an ellipsoid with ``squash`` ≠ 1: height / width) resting on y = 0."""
    phi = np.linspace(0.0, np.pi, rings + 1)
    r = radius * np.sin(phi)
    y = radius * squash * (1.0 - np.cos(phi))
    r[0] = r[-1] = 0.0
    return lathe(r, y, material, segments)

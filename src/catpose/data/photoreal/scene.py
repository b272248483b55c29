"""Scene descriptions of the photoreal check: held-out shapes, materials, worlds and cameras.

Everything here is pure numpy and deterministic from ``(seed, category, video index)``; nothing
imports Blender. :func:`build_video` draws one video (:class:`PhotorealVideo`);
:func:`write_scene` writes its meshes (PLY, via trimesh) and the JSON scene description that
the Blender side (:mod:`catpose.data.photoreal.blender_render`) renders; :func:`annotate` turns
the rendered frames into annotated :class:`~catpose.structures.Sample` s.

**Held out from training** (the point of the set):

- *shapes*: the generator's shape families (:data:`catpose.data.synth.shapes.FAMILIES`) drawn
  from a random stream training never uses. Training instances come from
  ``make_object(category, s)`` = ``FAMILIES[category](default_rng([s, c, 0x5EED]))`` with
  ``s = instance_seed(split, index, seed) ≥ 0``; held-out instances from
  ``default_rng([k, c, 0x5EED, HELDOUT_TAG, seed])`` (:func:`heldout_object`). numpy seeds a
  generator from the 32-bit words of its entropy list; for every training seed below 2^64 (a
  global ``seed`` below 4.6·10^12) the training words are ``[s, c, 0x5EED]`` or
  ``[s_lo, s_hi, c, 0x5EED]`` with ``c ≤ 8``, never equal to a held-out list (its third word is
  0x5EED, its fourth ``HELDOUT_TAG``). Each instance is further stretched by 0.88–1.12 per axis
  (equal in x and z for rotationally symmetric ones), which training never does.
- *materials*: Blender procedural shader textures (noise, voronoi, wave, brick, magic) on a
  principled BSDF with varied roughness / metallic / specular / transmission / coat, not the
  generator's Blinn-Phong photo and pattern textures.
- *backgrounds and light*: Blender's bundled studio-light HDR environments (real HDR
  photographs, CC0, Poly Haven) light the scene and form the visible background; a textured table
  or floor carries path-traced contact shadows; an optional soft area light.
- *image process*: Cycles path tracing (global illumination, glossy reflections, refraction),
  AgX tone mapping, OpenImageDenoise — not the generator's OpenGL rasteriser.

Frames: the catpose world is +y up with the ground / table top at y = 0 (as in
:mod:`catpose.data.synth`); Blender's world is +z up: ``p_blender = A · p_catpose`` with
:data:`A_BLENDER_FROM_CATPOSE` (x → x, y → z, z → −y). Cameras are written for Blender as
``T_world_from_cam`` in Blender's camera frame (+x right, +y up, looking down −z:
:func:`blender_world_from_cam`); the records get Objectron's ``camera/extrinsics`` (its own,
portrait-rotated camera frame: :func:`world_from_cam_objectron`). Pixel coordinates follow :class:`~catpose.geometry.camera.Camera`
(``u = fx·X/Z + cx`` from the image's left edge; pixel i spans [i, i + 1]), as in the project's
GL renderer and in Blender.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from catpose.data.synth.camera_path import CameraPath, orbit_path
from catpose.data.synth.primitives import Mesh
from catpose.data.synth.shapes import FAMILIES, ObjectModel
from catpose.geometry.camera import M_CV_TO_GL, Camera
from catpose.geometry.se3 import rotation_y
from catpose.structures import CATEGORIES, ObjectAnnotation, Plane, Sample

#: Fourth word of every held-out instance's seed list (see the module docstring).
HELDOUT_TAG = 0x9407
#: Batch number of the sequence ids (``cup/batch-900/3``), so they never collide with a
#: generator's or Objectron's ids.
SEQUENCE_BATCH = 900
SCENE_VERSION = 1

#: catpose world (+y up) → Blender world (+z up).
A_BLENDER_FROM_CATPOSE = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])

#: Blender's bundled HDR environments (``datafiles/studiolights/world``) and a light strength
#: multiplier for each, so that every one exposes like a daylight photograph under AgX.
HDRIS = {"city": 1.0, "courtyard": 1.0, "forest": 1.0, "interior": 1.6, "night": 3.5,
         "studio": 1.0, "sunrise": 1.0, "sunset": 1.0}

PATTERNS = ("plain", "noise", "voronoi", "wave", "brick", "magic")
_PRINT_ROLES = {"print_front", "print_side", "print_back", "cover", "cover_back", "label"}
_RUBBER_ROLES = {"tyre", "sole", "caster"}
_DARK_GLASS_ROLES = {"screen", "lens_glass"}
_METAL_ROLES = {"metal", "bar"}


def heldout_object(category: str, index: int, seed: int = 0) -> ObjectModel:
    """The ``index``-th held-out instance of ``category`` (never a training instance).

    Returns the family's model drawn from the held-out stream and stretched 0.88–1.12 per axis
    (x = z for symmetric models), resting on y = 0. ``instance_seed`` is ``index``; identify it
    by :func:`heldout_instance_id`, not by its seed.
    """
    if category not in FAMILIES:
        raise ValueError(f"unknown category {category!r}; expected one of {', '.join(CATEGORIES)}")
    if index < 0 or seed < 0:
        raise ValueError(f"index and seed must be >= 0, got index={index}, seed={seed}")
    c = CATEGORIES.index(category)
    rng = np.random.default_rng([int(index), c, 0x5EED, HELDOUT_TAG, int(seed)])
    m = FAMILIES[category](rng, int(index))
    s = rng.uniform(0.88, 1.12, 3)
    if m.symmetric:
        s[2] = s[0]
    mesh = m.mesh.scaled(s)
    return ObjectModel(m.category, mesh, m.roles, m.symmetric, m.mug, m.variant, int(index))


def heldout_instance_id(category: str, index: int, seed: int = 0) -> str:
    """``"photoreal:<category>:<seed>:<index>"``."""
    return f"photoreal:{category}:{int(seed)}:{int(index)}"


def _hsv(h: float, s: float, v: float) -> list[float]:
    """HSV in [0, 1] → linear RGB (v is squared: a rough sRGB → linear)."""
    i = int(h * 6) % 6
    f = h * 6 - int(h * 6)
    p, q, t = v * (1 - s), v * (1 - f * s), v * (1 - (1 - f) * s)
    rgb = [(v, t, p), (q, v, p), (p, v, t), (p, q, v), (t, p, v), (v, p, q)][i]
    return [float(x) ** 2.2 for x in rgb]


def _color(rng: np.random.Generator, sat=(0.0, 0.9), val=(0.15, 0.95)) -> list[float]:
    return _hsv(float(rng.random()), float(rng.uniform(*sat)), float(rng.uniform(*val)))


def _pair(rng: np.random.Generator, contrast: float, **kw) -> tuple[list[float], list[float]]:
    a = _color(rng, **kw)
    b = [float(np.clip(x * (1 + rng.uniform(-contrast, contrast)) + rng.uniform(-0.05, 0.05), 0, 1))
         for x in a]
    if rng.random() < 0.3:
        b = _color(rng, **kw)
    return a, b


def sample_material(rng: np.random.Generator, role: str) -> dict:
    """A held-out Blender material (the ``MATERIAL`` dict of the scene JSON) for a part ``role``."""
    pattern = str(rng.choice(PATTERNS, p=[0.25, 0.25, 0.12, 0.14, 0.08, 0.16]))
    a, b = _pair(rng, 0.6)
    mat = {"pattern": pattern, "color_a": a, "color_b": b, "scale": float(np.exp(rng.uniform(np.log(4), np.log(80)))),
           "detail": float(rng.uniform(1, 8)), "distortion": float(rng.uniform(0, 3)),
           "roughness": float(rng.uniform(0.15, 0.9)), "metallic": 0.0, "specular": float(rng.uniform(0.2, 0.8)),
           "transmission": 0.0, "ior": 1.45, "coat": float(rng.uniform(0, 0.6)) if rng.random() < 0.3 else 0.0,
           "bump": float(rng.uniform(0.0, 0.4)) if rng.random() < 0.5 else 0.0}
    if role in _PRINT_ROLES:  # printed cardboard / paper / labels: colourful, matte
        a, b = _pair(rng, 1.0, sat=(0.4, 1.0), val=(0.3, 1.0))
        mat.update(pattern=str(rng.choice(["wave", "magic", "brick", "voronoi", "noise"])), color_a=a, color_b=b,
                   roughness=float(rng.uniform(0.3, 0.8)), bump=0.0)
    elif role in _RUBBER_ROLES:
        v = float(rng.uniform(0.01, 0.06))
        mat.update(pattern="noise", color_a=[v] * 3, color_b=[v * 1.5] * 3, roughness=float(rng.uniform(0.6, 0.95)),
                   specular=0.3, bump=float(rng.uniform(0.1, 0.5)), coat=0.0, scale=float(rng.uniform(50, 200)))
    elif role in _DARK_GLASS_ROLES:
        v = float(rng.uniform(0.0, 0.02))
        mat.update(pattern="plain", color_a=[v] * 3, roughness=float(rng.uniform(0.02, 0.15)), specular=0.8,
                   coat=0.0, bump=0.0)
    elif role in _METAL_ROLES or (role in ("frame", "legs", "trim") and rng.random() < 0.4):
        a = _color(rng, sat=(0.0, 0.25), val=(0.5, 0.95))
        mat.update(pattern=str(rng.choice(["plain", "noise"])), color_a=a, color_b=[x * 0.8 for x in a],
                   metallic=1.0, roughness=float(rng.uniform(0.1, 0.5)), bump=0.0)
    elif role == "pages":
        v = float(rng.uniform(0.6, 0.85))
        mat.update(pattern="wave", color_a=[v, v, v * 0.92], color_b=[v * 0.9, v * 0.9, v * 0.82],
                   roughness=0.8, scale=float(rng.uniform(100, 300)), bump=0.05, coat=0.0)
    elif role == "body" and rng.random() < 0.35:  # glass / clear plastic (bottles, cups)
        a = _color(rng, sat=(0.0, 0.6), val=(0.7, 1.0))
        mat.update(pattern="plain", color_a=a, transmission=1.0, ior=float(rng.uniform(1.4, 1.55)),
                   roughness=float(rng.uniform(0.0, 0.15)), metallic=0.0, coat=0.0, bump=0.0)
    return mat


def ground_material(rng: np.random.Generator) -> dict:
    """A floor or table-top material: wood, tiles, carpet, stone or concrete (scale in metres)."""
    kind = str(rng.choice(["wood", "tiles", "carpet", "stone", "concrete"]))
    if kind == "wood":
        a = _hsv(float(rng.uniform(0.04, 0.11)), float(rng.uniform(0.4, 0.8)), float(rng.uniform(0.3, 0.8)))
        return {"pattern": "wave", "color_a": a, "color_b": [x * 0.6 for x in a], "scale": float(rng.uniform(1.5, 6)),
                "distortion": float(rng.uniform(4, 12)), "detail": 3.0, "roughness": float(rng.uniform(0.25, 0.7)),
                "specular": 0.5, "coat": float(rng.uniform(0, 0.5)), "bump": 0.05}
    if kind == "tiles":
        a, b = _pair(rng, 0.3, sat=(0.0, 0.4), val=(0.3, 0.95))
        return {"pattern": "brick", "color_a": a, "color_b": b, "mortar": _color(rng, sat=(0, 0.2), val=(0.3, 0.8)),
                "scale": float(rng.uniform(0.8, 3)), "roughness": float(rng.uniform(0.1, 0.6)), "specular": 0.6,
                "bump": 0.0}
    if kind == "carpet":
        a, b = _pair(rng, 0.4, sat=(0.1, 0.7), val=(0.2, 0.8))
        return {"pattern": "noise", "color_a": a, "color_b": b, "scale": float(rng.uniform(20, 120)),
                "detail": 8.0, "roughness": 0.95, "specular": 0.2, "bump": float(rng.uniform(0.2, 0.6))}
    if kind == "stone":
        a, b = _pair(rng, 0.5, sat=(0.0, 0.3), val=(0.3, 0.9))
        return {"pattern": str(rng.choice(["magic", "voronoi"])), "color_a": a, "color_b": b,
                "scale": float(rng.uniform(1, 6)), "distortion": float(rng.uniform(0.5, 2)),
                "roughness": float(rng.uniform(0.1, 0.5)), "specular": 0.6, "bump": 0.1}
    a, b = _pair(rng, 0.3, sat=(0.0, 0.15), val=(0.3, 0.7))
    return {"pattern": "noise", "color_a": a, "color_b": b, "scale": float(rng.uniform(3, 15)), "detail": 10.0,
            "roughness": float(rng.uniform(0.6, 0.95)), "specular": 0.4, "bump": 0.3}


@dataclass(frozen=True, eq=False)
class PhotorealVideo:
    """One planned photoreal video, fully determined by ``(seed, category, index)``.

    Attributes:
        category, index, seed: which video.
        model: the held-out instance (object frame: +y up, +z front, on y = 0).
        yaw: rotation of the object about world +y (radians).
        position: (3,) world position of the object frame's origin (catpose world, +y up).
        materials: one Blender material per ``model.roles`` slot.
        path: the hand-held camera path (intrinsics, ``T_cv_from_world`` per frame, 30 fps).
        ground: the scene JSON's ``ground`` entry (Blender world frame).
        world: the scene JSON's ``world`` entry (HDRI path filled in by :func:`write_scene`).
        lights: the scene JSON's ``lights`` (Blender world frame).
        samples: Cycles samples per pixel.
    """

    category: str
    index: int
    seed: int
    model: ObjectModel
    yaw: float
    position: np.ndarray
    materials: tuple[dict, ...]
    path: CameraPath
    ground: dict
    world: dict
    lights: tuple[dict, ...]
    samples: int = 16

    @property
    def sequence_id(self) -> str:
        return f"{self.category}/batch-{SEQUENCE_BATCH}/{self.seed * 10_000 + self.index}"

    @property
    def instance_id(self) -> str:
        return heldout_instance_id(self.category, self.index, self.seed)

    @property
    def R_world_from_obj(self) -> np.ndarray:
        return rotation_y(self.yaw)

    @property
    def T_world_from_obj(self) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3] = self.R_world_from_obj
        T[:3, 3] = self.position
        return T

    @property
    def box_center_world(self) -> np.ndarray:
        return self.R_world_from_obj @ self.model.box_center + self.position


def _blender_matrix(T_catpose: np.ndarray) -> np.ndarray:
    A = np.eye(4)
    A[:3, :3] = A_BLENDER_FROM_CATPOSE
    return A @ T_catpose


def world_from_cam_objectron(T_cv_from_world: np.ndarray) -> np.ndarray:
    """(4, 4) camera pose in the Objectron camera frame (``camera/extrinsics``) from (4, 4) T_cv_from_world."""
    T = np.eye(4)
    R_wc = T_cv_from_world[:3, :3].T
    T[:3, :3] = R_wc @ M_CV_TO_GL
    T[:3, 3] = -R_wc @ T_cv_from_world[:3, 3]
    return T


#: OpenCV camera frame (x right, y down, z forward) → Blender's camera frame (x right, y up,
#: looking down −z). (Objectron's camera frame is different again: see ``M_CV_TO_GL``.)
M_CV_TO_BLENDER_CAM = np.diag([1.0, -1.0, -1.0])


def blender_world_from_cam(T_cv_from_world: np.ndarray) -> np.ndarray:
    """(4, 4) Blender camera pose (Blender world, Blender camera frame) from (4, 4) T_cv_from_world
    (catpose world)."""
    T = np.eye(4)
    R_wc = T_cv_from_world[:3, :3].T
    T[:3, :3] = R_wc @ M_CV_TO_BLENDER_CAM
    T[:3, 3] = -R_wc @ T_cv_from_world[:3, 3]
    return _blender_matrix(T)


def _table(rng: np.random.Generator, center_xz: np.ndarray, footprint: float) -> dict:
    """A table top (y = 0) under the object, legs and a floor (Blender frame)."""
    size = footprint + rng.uniform(0.25, 0.9, 2)
    off = rng.uniform(-0.3, 0.3, 2) * (size - footprint)
    cx, cz = center_xz + off
    height = float(rng.uniform(0.45, 0.8))
    leg_mat = ground_material(rng) if rng.random() < 0.5 else sample_material(rng, "legs")
    legs = [{"radius": float(rng.uniform(0.015, 0.035)), "z0": -height,
             "xy": [float(cx + sx * (size[0] / 2 - 0.05)), float(-(cz + sz * (size[1] / 2 - 0.05)))],
             "material": leg_mat} for sx in (-1, 1) for sz in (-1, 1)]
    return {"size": [float(size[0]), float(size[1])], "thickness": float(rng.uniform(0.02, 0.05)),
            "center": [float(cx), float(-cz)], "material": ground_material(rng), "legs": legs,
            "floor": {"z": -height, "size": [40.0, 40.0], "material": ground_material(rng)}}


def build_video(category: str, index: int, n_frames: int, size: tuple[int, int] = (480, 640), seed: int = 0,
                samples: int = 16, table_prob: float = 0.6) -> PhotorealVideo:
    """Plan the ``index``-th photoreal video of ``category`` (deterministic in its arguments).

    Camera: Objectron-like hand-held orbit (:func:`~catpose.data.synth.camera_path.orbit_path`)
    with mean elevation 5–65° (± wobble), f ≈ 0.82·H, the object filling 40–80 % of the
    image's smaller side. Objects smaller than 0.35 m (radius) stand on a table with
    probability ``table_prob``, otherwise on the floor.
    """
    if category not in CATEGORIES:
        raise ValueError(f"unknown category {category!r}; expected one of {', '.join(CATEGORIES)}")
    if n_frames < 1:
        raise ValueError(f"n_frames: expected >= 1, got {n_frames}")
    w, h = size
    model = heldout_object(category, index, seed)
    rng = np.random.default_rng([int(seed), CATEGORIES.index(category), int(index), 0x9407, 0x5CE4E])
    mats = tuple(sample_material(rng, role) for role in model.roles)
    yaw = float(rng.uniform(0, 2 * np.pi))
    c = rotation_y(yaw) @ model.box_center
    position = np.array([-c[0], 0.0, -c[2]])
    target = rotation_y(yaw) @ model.box_center + position
    path = orbit_path(rng, target, model.radius, n_frames, w, h, fill=(0.4, 0.8), elevation_deg=(5.0, 65.0))
    footprint = float(np.hypot(model.box_scale[0], model.box_scale[2]))
    if model.radius < 0.35 and rng.random() < table_prob:
        ground = _table(rng, target[[0, 2]], footprint)
    else:
        ground = {"size": [40.0, 40.0], "thickness": 0.02, "center": [0.0, 0.0], "material": ground_material(rng),
                  "legs": None, "floor": None}
    name = str(rng.choice(sorted(HDRIS)))
    strength = HDRIS[name] * float(np.exp(rng.uniform(np.log(0.6), np.log(1.6))))
    world = {"hdri_name": name, "strength": strength, "rotation": float(rng.uniform(0, 2 * np.pi)),
             "background_strength": strength * float(rng.uniform(0.8, 1.2))}
    lights: list[dict] = []
    if rng.random() < 0.5:  # a soft key light (window, lamp)
        elev, az = rng.uniform(np.deg2rad(30), np.deg2rad(75)), rng.uniform(0, 2 * np.pi)
        dist = float(rng.uniform(1.0, 3.0)) * max(1.0, model.radius * 3)
        loc = target + dist * np.array([np.cos(elev) * np.sin(az), np.sin(elev), np.cos(elev) * np.cos(az)])
        warm = float(rng.uniform(-0.15, 0.15))
        lights.append({"type": "AREA", "location": (A_BLENDER_FROM_CATPOSE @ loc).tolist(),
                       "size": float(rng.uniform(0.3, 1.5)), "energy": float(rng.uniform(20, 120) * dist ** 2),
                       "color": [1 + warm, 1.0, 1 - warm]})
    return PhotorealVideo(category, int(index), int(seed), model, yaw, position, mats, path, ground, world,
                          tuple(lights), int(samples))


def _slot_mesh(mesh: Mesh, slot: int):
    """The faces of material ``slot`` as a trimesh (vertices compacted), or None if it has none."""
    import trimesh

    faces = mesh.faces[mesh.material[mesh.faces[:, 0]] == slot]
    if len(faces) == 0:
        return None
    faces = orient_faces(mesh.positions, mesh.normals, faces)
    used, inv = np.unique(faces.reshape(-1), return_inverse=True)
    return trimesh.Trimesh(mesh.positions[used].astype(np.float64), inv.reshape(-1, 3),
                           vertex_normals=mesh.normals[used].astype(np.float64), process=False)


def orient_faces(positions: np.ndarray, normals: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(M, 3) faces with their winding flipped where it disagrees with the vertex normals.

    The generator's rasteriser draws both sides and shades with the vertex normals, so its
    meshes' winding is arbitrary (half the faces of a rounded box wind inwards); a path tracer
    takes the face's side from its winding, and a shading normal opposite to it renders black.
    """
    p = positions[faces].astype(np.float64)
    g = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    n = normals[faces].astype(np.float64).sum(axis=1)
    flip = (g * n).sum(axis=1) < 0
    out = faces.copy()
    out[flip] = out[flip][:, [0, 2, 1]]
    return out


def scene_description(video: PhotorealVideo, hdri_dir: str | os.PathLike, mesh_files: list[tuple[int, str, np.ndarray]],
                      threads: int = 0) -> dict:
    """The JSON scene description of ``video`` (see :mod:`~catpose.data.photoreal.blender_render`).

    Args:
        hdri_dir: folder of the HDR environments (``<bpy>/datafiles/studiolights/world``).
        mesh_files: (slot, file name relative to the scene file, (2, 3) bounds) per written mesh.
        threads: Cycles threads (0 = all cores).
    """
    cam = video.path.camera
    M = _blender_matrix(video.T_world_from_obj)
    objects = [{"mesh": name, "matrix_world": M.reshape(-1).tolist(), "bounds": b.tolist(),
                "material": video.materials[slot], "smooth": True} for slot, name, b in mesh_files]
    cams = [blender_world_from_cam(T).reshape(-1).tolist() for T in video.path.T_cv_from_world]
    world = dict(video.world)
    world["hdri"] = str(Path(hdri_dir) / f"{world['hdri_name']}.exr")
    return {"version": SCENE_VERSION, "width": cam.width, "height": cam.height, "samples": video.samples,
            "seed": int(video.seed * 100_003 + CATEGORIES.index(video.category) * 1009 + video.index),
            "threads": int(threads), "denoise": True, "max_bounces": 4,
            "intrinsics": {"fx": cam.fx, "fy": cam.fy, "cx": cam.cx, "cy": cam.cy},
            "cameras": cams, "objects": objects, "ground": video.ground, "world": world,
            "lights": list(video.lights), "sequence_id": video.sequence_id, "instance_id": video.instance_id}


def write_scene(video: PhotorealVideo, folder: str | os.PathLike, hdri_dir: str | os.PathLike,
                threads: int = 0) -> Path:
    """Write ``folder/part_K.ply`` (one per material slot, object frame, metres) and
    ``folder/scene.json`` (atomically); returns the scene file."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    files = []
    for slot in range(len(video.model.roles)):
        tm = _slot_mesh(video.model.mesh, slot)
        if tm is None:
            continue
        name = f"part_{slot}.ply"
        tmp = folder / (name + ".tmp")
        tmp.write_bytes(tm.export(file_type="ply", encoding="binary"))
        os.replace(tmp, folder / name)
        files.append((slot, name, np.asarray(tm.bounds)))
    spec = scene_description(video, hdri_dir, files, threads)
    path = folder / "scene.json"
    tmp = folder / "scene.json.tmp"
    tmp.write_text(json.dumps(spec, indent=1) + "\n")
    os.replace(tmp, path)
    return path


def ground_plane(T_cv_from_world: np.ndarray, point_world: np.ndarray) -> Plane:
    """The support plane (world y = 0) in the Objectron camera frame, through the point of it below
    ``point_world``."""
    R, t = T_cv_from_world[:3, :3], T_cv_from_world[:3, 3]
    c_cv = R @ np.array([point_world[0], 0.0, point_world[2]]) + t
    n_cv = R @ np.array([0.0, 1.0, 0.0])
    return Plane(M_CV_TO_GL @ c_cv, M_CV_TO_GL @ n_cv)


def frame_annotation(video: PhotorealVideo, i: int, visibility: float = 1.0) -> ObjectAnnotation:
    """The exact ground truth of frame ``i``: the tight box of the (stretched) instance."""
    T = video.path.T_cv_from_world[i]
    R_cv = T[:3, :3] @ video.R_world_from_obj
    t_cv = T[:3, :3] @ video.box_center_world + T[:3, 3]
    m = video.model
    return ObjectAnnotation.from_pose(m.category, R_cv, t_cv, m.box_scale, video.path.camera,
                                      visibility=float(visibility), symmetric=bool(m.symmetric), mug=bool(m.mug),
                                      object_id=0, instance_id=video.instance_id)


def annotate(video: PhotorealVideo, images: list[np.ndarray], visibilities: list[float] | None = None) -> list[Sample]:
    """Annotated samples from the rendered frames ``images`` ((H, W, 3) uint8 RGB, one per camera)."""
    n = len(video.path)
    if len(images) != n:
        raise ValueError(f"{video.sequence_id}: expected {n} rendered frames, got {len(images)}")
    cam: Camera = video.path.camera
    vis = visibilities if visibilities is not None else [1.0] * n
    out = []
    for i, img in enumerate(images):
        T = video.path.T_cv_from_world[i]
        out.append(Sample(image=img, camera=cam, objects=(frame_annotation(video, i, vis[i]),),
                          plane=ground_plane(T, video.box_center_world), sequence_id=video.sequence_id,
                          frame_id=i, timestamp_us=float(video.path.timestamps_us[i]),
                          T_world_from_cam=world_from_cam_objectron(T)))
    return out

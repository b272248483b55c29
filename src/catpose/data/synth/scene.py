"""Scene composition: target objects on a textured ground, a photo/procedural backdrop,
random lighting, distractor objects and occluders, and a hand-held camera path.

World frame: +y up, ground plane y = 0. Target objects (the annotated ones, all of one
category) stand near the origin; distractors (other categories, never annotated) and occluders
(simple shapes placed between the camera path and a target) stand around them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from catpose.data.synth.camera_path import CameraPath, orbit_path
from catpose.data.synth.materials import (
    Material,
    background_texture,
    random_color,
    sample_material,
    surface_texture,
)
from catpose.data.synth.primitives import (
    Mesh,
    cylinder,
    disc,
    grid_faces,
    make_mesh,
    merge,
    rounded_box,
)
from catpose.data.synth.render import Drawable, Lighting, ShadowCaster
from catpose.data.synth.shapes import ObjectModel
from catpose.geometry.se3 import rigid_transform, rotation_y
from catpose.structures import CATEGORIES

#: How dark each category's soft ground shadow is (sparse objects cast lighter shadows).
SHADOW_STRENGTH = {"bike": 0.3, "chair": 0.45, "laptop": 0.6}


@dataclass(frozen=True, eq=False)
class PlacedObject:
    """An object standing on the ground.

    Attributes:
        model: the object in its own frame (+y up, +z front).
        materials: one per ``model.roles``.
        yaw: rotation about world +y, radians.
        position: (3,) world position of the object frame's origin (y = 0: on the ground).
        render_id: id in the rendered id image (1..255).
        annotated: a target of the video's category (gets a ground-truth annotation).
        instance_id: identity of the instance (for instance-disjoint splits).
    """

    model: ObjectModel
    materials: tuple[Material, ...]
    yaw: float
    position: np.ndarray
    render_id: int
    annotated: bool
    instance_id: str = ""

    @property
    def R_world_from_obj(self) -> np.ndarray:
        return rotation_y(self.yaw)

    @property
    def T_world_from_obj(self) -> np.ndarray:
        return rigid_transform(self.R_world_from_obj, self.position)

    @property
    def box_center_world(self) -> np.ndarray:
        return self.R_world_from_obj @ self.model.box_center + self.position

    @property
    def footprint_radius(self) -> float:
        s = self.model.box_scale
        return float(np.hypot(s[0], s[2]) / 2)

    def drawable(self) -> Drawable:
        return Drawable(self.model.mesh, self.materials, self.T_world_from_obj, self.render_id, "lit")

    def caster(self) -> ShadowCaster:
        c = self.box_center_world
        s = self.model.box_scale
        return ShadowCaster((float(c[0]), float(c[2])), (float(s[0] / 2), float(s[2] / 2)), float(self.yaw),
                            float(s[1]), SHADOW_STRENGTH.get(self.model.category, 0.7))


@dataclass(frozen=True, eq=False)
class Scene:
    """Everything one video renders.

    Attributes:
        objects: placed objects, annotated targets first.
        scenery: ground and backdrop drawables (render id 0).
        lighting: the light.
        path: the camera path.
    """

    objects: tuple[PlacedObject, ...]
    scenery: tuple[Drawable, ...]
    lighting: Lighting
    path: CameraPath

    @property
    def targets(self) -> tuple[PlacedObject, ...]:
        return tuple(o for o in self.objects if o.annotated)

    def drawables(self) -> list[Drawable]:
        # Front to back (objects, ground, backdrop) so early depth rejection skips hidden pixels.
        return [o.drawable() for o in self.objects] + list(self.scenery)

    def casters(self) -> list[ShadowCaster]:
        return [o.caster() for o in self.objects]


@dataclass(frozen=True)
class SceneOptions:
    """Knobs of scene composition.

    Attributes:
        max_distractors: up to this many objects of other categories around the targets.
        occluder_prob: probability of an occluder between the camera path and the target.
        table_prob: probability that the objects stand on a table (its top is the ground plane,
            y = 0) above a floor, instead of on an unbounded ground.
        fill: range of the image fraction the target group spans.
        elevation_deg: range of the mean camera elevation (Objectron: 0–70°).
        shading: ``"pbr"`` (GGX + Fresnel, per-material roughness, environment light tinted by
            the backdrop and ground photos) or ``"phong"`` (the older Blinn-Phong).
        shadows: ``"map"`` (a PCF-filtered shadow map of the key light: objects shadow the
            ground, each other and themselves, with a per-video penumbra) or ``"footprint"``
            (analytic soft shadows on the ground only). Contact shadows are drawn either way.
        max_clutter: up to this many unannotated household-like clutter objects that belong
            to none of the nine categories (plates, bowls, fruit, cans, vases, lamps, plant
            pots, remote controls, boxes, …).
        annotate_distractors: annotate the distractors of the nine categories as instances of
            their own category (hard negatives for one category are then positives for a
            multi-category model); clutter and occluders stay unannotated.
        object_occluders: an occluder is a clutter object or an object of another category
            half of the time (otherwise a plain box or cylinder).
        camera_effects: with post-processing on, the phone-camera pipeline (motion blur along
            the camera path, defocus, exposure and white balance, vignetting, tone curve,
            noise, JPEG re-compression; see ``video._PhoneCamera``); ``False``: mild blur and
            noise only.
        muted_scenery: floors, table tops and procedural walls in the low-saturation colours
            of real rooms (wood, tiles, carpet, plaster); ``False``: any colour.
        plain_surfaces: probability that a floor or table top is a plain surface (one muted
            colour, a faint low-frequency variation: :func:`~catpose.data.synth.materials.plain_surface`)
            instead of a textured one; 0 (the default) leaves the random draws, and so older
            data sets, unchanged.
    """

    max_distractors: int = 2
    occluder_prob: float = 0.3
    table_prob: float = 0.4
    fill: tuple[float, float] = (0.4, 0.85)
    elevation_deg: tuple[float, float] = (3.0, 70.0)
    shading: str = "pbr"
    shadows: str = "map"
    max_clutter: int = 3
    annotate_distractors: bool = False
    object_occluders: bool = True
    muted_scenery: bool = True
    camera_effects: bool = True
    plain_surfaces: float = 0.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.plain_surfaces <= 1.0:
            raise ValueError(f"SceneOptions.plain_surfaces: expected a probability in [0, 1], got {self.plain_surfaces}")
        if self.shading not in ("pbr", "phong"):
            raise ValueError(f"SceneOptions.shading: expected 'pbr' or 'phong', got {self.shading!r}")
        if self.shadows not in ("map", "footprint"):
            raise ValueError(f"SceneOptions.shadows: expected 'map' or 'footprint', got {self.shadows!r}")
        if self.max_clutter < 0 or self.max_distractors < 0:
            raise ValueError(f"SceneOptions: max_clutter and max_distractors must be >= 0, got "
                             f"{self.max_clutter}, {self.max_distractors}")


def _ground(rng: np.random.Generator, center: np.ndarray, half: float = 20.0, floor_y: float = 0.0,
            muted: bool = True, plain: float = 0.0) -> Drawable:
    tile = rng.uniform(0.25, 1.5)
    pos = np.array([[-half, 0, -half], [half, 0, -half], [-half, 0, half], [half, 0, half]], np.float64)
    uv = (pos[:, [0, 2]] + half) / (2 * half)
    mesh = make_mesh(pos, grid_faces(2, 2), uv, 0, normals=np.tile([0.0, 1.0, 0.0], (4, 1)))
    mat = Material(np.ones(3), surface_texture(rng, muted=muted, plain=plain), 1.0, 2 * half / tile, rng.uniform(0.0, 0.4), rng.uniform(4, 40))
    T = rigid_transform(translation=[center[0], floor_y, center[2]])
    return Drawable(mesh, (mat,), T, 0, "ground" if floor_y == 0.0 else "lit")


def _table(rng: np.random.Generator, placed: list[PlacedObject], target: np.ndarray,
           muted: bool = True, plain: float = 0.0) -> tuple[Drawable, ...]:
    """A table whose top (y = 0, receiving the shadows) holds every placed object, its legs, and
    a floor below it."""
    xz = np.array([[p.box_center_world[0], p.box_center_world[2]] for p in placed])
    r = np.array([p.footprint_radius for p in placed])
    lo = (xz - r[:, None]).min(0) - rng.uniform(0.03, 0.4, 2)
    hi = (xz + r[:, None]).max(0) + rng.uniform(0.03, 0.4, 2)
    size = np.maximum(hi - lo, 0.3)
    center = (lo + hi) / 2
    height, thick = rng.uniform(0.45, 0.8), rng.uniform(0.02, 0.05)
    top_mat = Material(np.ones(3), surface_texture(rng, muted=muted, plain=plain), 1.0, float(rng.choice([1.0, 2.0])), rng.uniform(0.0, 0.5),
                       rng.uniform(8, 60))
    top = rounded_box([size[0], thick, size[1]], min(0.01, thick / 3), 0, center=[0, -thick / 2, 0])
    legs = [cylinder(rng.uniform(0.015, 0.035), height - thick, 0, 12, y0=-height)
            .translated([sx * (size[0] / 2 - 0.05), 0, sz * (size[1] / 2 - 0.05)]) for sx in (-1, 1) for sz in (-1, 1)]
    T = rigid_transform(translation=[center[0], 0.0, center[1]])
    leg_mat = sample_material(rng, "legs")
    floor = _ground(rng, target, floor_y=-height, muted=muted, plain=plain)
    return (Drawable(top, (top_mat,), T, 0, "ground"), Drawable(merge(legs), (leg_mat,), T, 0, "lit"), floor)


def _backdrop(rng: np.random.Generator, center: np.ndarray, radius: float, floor_y: float = 0.0,
              muted: bool = True) -> Drawable:
    segments, height = 48, radius * 2.0
    theta = np.linspace(0, 2 * np.pi, segments + 1)
    ys = np.array([floor_y - 0.01, height])
    pos = np.stack(np.broadcast_arrays(radius * np.sin(theta)[None], ys[:, None], radius * np.cos(theta)[None]), -1)
    repeats = float(rng.integers(3, 8))
    uv = np.stack(np.broadcast_arrays(theta[None] / (2 * np.pi), np.array([0.0, 1.0])[:, None]), -1)
    normals = -pos * np.array([1.0, 0.0, 1.0]) / radius
    mesh = make_mesh(pos.reshape(-1, 3), grid_faces(2, segments + 1), uv.reshape(-1, 2), 0, normals=normals.reshape(-1, 3))
    uvs = mesh.uvs * np.array([repeats, 1.0], np.float32)
    wall = Mesh(mesh.positions, mesh.normals, uvs, mesh.faces, mesh.material)
    # A ceiling closes the top (seen when the camera is near the wall and low).
    ceiling = disc(radius, height, False, 0, segments)
    ceiling = Mesh(ceiling.positions, ceiling.normals, ceiling.uvs * np.float32(repeats / 2), ceiling.faces,
                   ceiling.material)
    mesh = merge([wall, ceiling])
    mat = Material(np.ones(3), background_texture(rng, muted=muted), 1.0, 1.0, 0.0, 1.0)
    T = rigid_transform(translation=[center[0], 0.0, center[2]])
    return Drawable(mesh, (mat,), T, 0, "unlit")


def random_lighting(rng: np.random.Generator, options: SceneOptions | None = None, scale: float = 0.1) -> Lighting:
    """A random key light, fill and ambient; ``scale`` (metres, the target group's radius) sets
    the range of the shadow penumbra (sharp sun to overcast)."""
    options = options or SceneOptions()
    elev, az = np.deg2rad(rng.uniform(25, 80)), rng.uniform(0, 2 * np.pi)
    direction = np.array([np.cos(elev) * np.sin(az), np.sin(elev), np.cos(elev) * np.cos(az)])
    warm = rng.uniform(-0.15, 0.15)
    tint = np.array([1 + warm, 1.0, 1 - warm])
    color = tint * rng.uniform(0.55, 1.0)
    ambient = np.array([1 - warm / 2, 1.0, 1 + warm / 2]) * rng.uniform(0.32, 0.65)
    f_elev, f_az = np.deg2rad(rng.uniform(10, 50)), az + np.pi + rng.uniform(-1.0, 1.0)
    fill_dir = np.array([np.cos(f_elev) * np.sin(f_az), np.sin(f_elev), np.cos(f_elev) * np.cos(f_az)])
    fill = np.array([1 - warm, 1.0, 1 + warm]) * rng.uniform(0.0, 0.3)
    gain = float(rng.uniform(0.6, 1.1))
    softness = float(scale * np.exp(rng.uniform(np.log(0.02), np.log(0.35))))
    env_mix = float(rng.uniform(0.3, 0.9))
    return Lighting(direction, color, ambient, gain, fill_dir, fill, pbr=options.shading == "pbr",
                    env_mix=env_mix, shadow_map=options.shadows == "map", shadow_softness=softness)


def occluder_model(rng: np.random.Generator, target_height: float, target_width: float) -> ObjectModel:
    """A plain box or cylinder sized relative to the target."""
    h = target_height * rng.uniform(0.25, 0.75)
    w = target_width * rng.uniform(0.15, 0.45)
    if rng.random() < 0.5:
        mesh = rounded_box([w, h, w * rng.uniform(0.5, 1.5)], 0.003, 0, center=[0, h / 2, 0])
    else:
        mesh = cylinder(w / 2, h, 0, 20)
    return ObjectModel("occluder", mesh, ("body",))


def _far_enough(xz: np.ndarray, r: float, placed: list[tuple[np.ndarray, float]], margin: float) -> bool:
    return all(np.linalg.norm(xz - p) > r + q + margin for p, q in placed)


def _blocks_fraction(xz: np.ndarray, r: float, eyes_xz: np.ndarray, target_xz: np.ndarray) -> float:
    """Fraction of frames whose eye→target segment (xz) passes within r of ``xz``."""
    d = target_xz - eyes_xz
    t = np.clip(((xz - eyes_xz) * d).sum(1) / np.maximum((d * d).sum(1), 1e-9), 0, 1)
    closest = eyes_xz + t[:, None] * d
    return float(np.mean(np.linalg.norm(closest - xz, axis=1) < r))


def _instance_id(model: ObjectModel) -> str:
    return f"synth:{model.category}:{int(model.instance_seed)}"


def compose_scene(rng: np.random.Generator, targets: list[tuple[ObjectModel, tuple[Material, ...], str]],
                  distractors: list[ObjectModel], n_frames: int, width: int, height: int,
                  options: SceneOptions | None = None, clutter: list[ObjectModel] | tuple = (),
                  occluders: list[ObjectModel] | tuple = ()) -> Scene:
    """Place targets, build the camera path around them, then add distractors, clutter and
    occluders.

    Args:
        targets: (model, materials, instance_id) of each annotated object (same category).
        distractors: candidate distractor models (other categories); each is placed if room,
            annotated when ``options.annotate_distractors``.
        clutter: candidate clutter models (none of the nine categories; never annotated).
        occluders: candidate occluder models (clutter or other categories), used instead of a
            plain box/cylinder half of the time when ``options.object_occluders``.
    """
    options = options or SceneOptions()
    placed: list[PlacedObject] = []
    used: list[tuple[np.ndarray, float]] = []
    for k, (model, mats, inst) in enumerate(targets):
        r = float(np.hypot(*model.box_scale[[0, 2]]) / 2)
        if k == 0:
            xz = np.zeros(2)
        else:
            for _ in range(50):
                ang = rng.uniform(0, 2 * np.pi)
                dist = used[0][1] + r + rng.uniform(0.01, 0.5 * r + 0.05)
                xz = used[0][0] + dist * np.array([np.sin(ang), np.cos(ang)])
                if _far_enough(xz, r, used, 0.01):
                    break
        yaw = rng.uniform(0, 2 * np.pi)
        c = rotation_y(yaw) @ model.box_center
        pos = np.array([xz[0] - c[0], 0.0, xz[1] - c[2]])
        placed.append(PlacedObject(model, mats, yaw, pos, len(placed) + 1, True, inst))
        used.append((xz, r))
    centers = np.array([p.box_center_world for p in placed])
    target = centers.mean(axis=0)
    radius = max(float(np.linalg.norm(c - target)) + p.model.radius for c, p in zip(centers, placed, strict=True))
    path = orbit_path(rng, target, radius, n_frames, width, height, options.fill, options.elevation_deg)
    eyes = np.array([path.eye(i) for i in range(len(path))])
    eyes_xz = eyes[:, [0, 2]]
    tgt_h = max(float(p.model.box_scale[1]) for p in placed)
    # Distractors and clutter: not on the camera path, rarely in the line of sight.
    extra = [(m, options.annotate_distractors) for m in distractors[: int(rng.integers(0, options.max_distractors + 1))]]
    extra += [(m, False) for m in list(clutter)[: int(rng.integers(0, options.max_clutter + 1))]]
    for model, annotate in extra:
        r = float(np.hypot(*model.box_scale[[0, 2]]) / 2)
        if model.radius > max(2.5 * radius, 0.35):  # a bike next to a cup would fill the frame
            continue
        for _ in range(30):
            ang = rng.uniform(0, 2 * np.pi)
            dist = radius + r + rng.uniform(0.05, 2.5 * radius + 0.3)
            xz = target[[0, 2]] + dist * np.array([np.sin(ang), np.cos(ang)])
            if (_far_enough(xz, r, used, 0.02) and np.min(np.linalg.norm(eyes_xz - xz, axis=1)) > r + 0.15
                    and _blocks_fraction(xz, r, eyes_xz, target[[0, 2]]) < 0.25):
                yaw = rng.uniform(0, 2 * np.pi)
                mats = tuple(sample_material(rng, role) for role in model.roles)
                c = rotation_y(yaw) @ model.box_center
                placed.append(PlacedObject(model, mats, yaw, np.array([xz[0] - c[0], 0.0, xz[1] - c[2]]),
                                           len(placed) + 1, annotate, _instance_id(model) if annotate else ""))
                used.append((xz, r))
                break
    if rng.random() < options.occluder_prob:
        occ = occluder_model(rng, tgt_h, 2 * radius)
        annotate_occ = False
        fitting = [m for m in occluders if m.box_scale[1] <= max(1.1 * tgt_h, 0.04) and m.radius <= 1.5 * radius]
        if options.object_occluders and fitting and rng.random() < 0.5:
            occ = fitting[int(rng.integers(len(fitting)))]
            annotate_occ = options.annotate_distractors and occ.category in CATEGORIES
        r = float(np.hypot(*occ.box_scale[[0, 2]]) / 2)
        i = int(rng.integers(len(eyes)))
        for _ in range(20):
            f = rng.uniform(0.3, 0.6)
            xz = target[[0, 2]] + f * (eyes_xz[i] - target[[0, 2]])
            xz = xz + rng.normal(0, 0.3 * radius, 2)
            if _far_enough(xz, r, used, 0.02) and np.min(np.linalg.norm(eyes_xz - xz, axis=1)) > r + 0.1:
                mats = tuple(sample_material(rng, role) for role in occ.roles)
                yaw = rng.uniform(0, 2 * np.pi)
                c = rotation_y(yaw) @ occ.box_center
                placed.append(PlacedObject(occ, mats, yaw, np.array([xz[0] - c[0], 0.0, xz[1] - c[2]]),
                                           len(placed) + 1, annotate_occ, _instance_id(occ) if annotate_occ else ""))
                used.append((xz, r))
                break
    max_eye = float(np.max(np.linalg.norm(eyes_xz - target[[0, 2]], axis=1)))
    backdrop_r = max(rng.uniform(3.0, 8.0), 1.5 * max_eye + 0.5)
    if rng.random() < options.table_prob and radius < 0.35:  # chairs and bikes stand on the floor
        mu = options.muted_scenery
        scenery = _table(rng, placed, target, mu, options.plain_surfaces) + (_backdrop(rng, target, backdrop_r, floor_y=-0.9, muted=mu),)
    else:
        scenery = (_ground(rng, target, muted=options.muted_scenery, plain=options.plain_surfaces),
                   _backdrop(rng, target, backdrop_r, muted=options.muted_scenery))
    return Scene(tuple(placed), scenery, random_lighting(rng, options, radius), path)


#: Rough largest bounding-sphere radius of each family (metres), to pick fitting distractors.
TYPICAL_RADIUS = {"bike": 1.0, "chair": 0.6, "laptop": 0.3, "cereal_box": 0.25, "book": 0.2,
                  "bottle": 0.2, "shoe": 0.18, "camera": 0.12, "cup": 0.09}


def random_distractor_categories(rng: np.random.Generator, category: str, n: int,
                                 max_radius: float = float("inf")) -> list[str]:
    """``n`` categories other than ``category`` whose objects are not much larger than
    ``max_radius`` (bikes and chairs are rare: they are large)."""
    others = [c for c in CATEGORIES if c != category and TYPICAL_RADIUS[c] <= max(max_radius, 0.12)]
    w = np.array([0.3 if c in ("bike", "chair") else 1.0 for c in others])
    return [str(x) for x in rng.choice(others, size=n, p=w / w.sum())]


__all__ = ["PlacedObject", "Scene", "SceneOptions", "compose_scene", "random_lighting", "random_color"]

"""Procedural shape families for the nine Objectron categories.

Every family draws one instance from a seeded ``numpy.random.Generator`` and returns an
:class:`ObjectModel` in the Objectron object frame: **+y up, +z front**, the object resting on
``y = 0``. The ground-truth cuboid is the tight axis-aligned box of the mesh in that frame
(:attr:`ObjectModel.box_center`, :attr:`ObjectModel.box_scale`); its centre is generally not the
frame origin.

Front (+z) per category: bottle — label side; cup — the handle is on +x (the viewer's right when
looking at the front); book — lying: the cover is +y and the spine −x, standing: the cover is +z;
cereal_box — the printed front; laptop — the user side (the screen hinges at −z and faces +z);
chair — the sitting side (the back is at −z); camera — the lens axis; shoe — the toe; bike — the
front wheel.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from catpose.data.synth.primitives import (
    Mesh,
    cylinder,
    disc,
    lathe,
    loft,
    merge,
    rounded_box,
    segment,
    sphere,
    torus,
    tube,
)
from catpose.geometry.se3 import rotation_x, rotation_y, rotation_z
from catpose.structures import CATEGORIES

#: Rotation taking +y to +z (lathe axis → front).
Y_TO_Z = rotation_x(np.pi / 2)
#: Rotation taking +y to +x.
Y_TO_X = rotation_z(-np.pi / 2)


@dataclass(frozen=True, eq=False)
class ObjectModel:
    """One object instance in its Objectron object frame (+y up, +z front, metres).

    Attributes:
        category: Objectron category name.
        mesh: the geometry; ``mesh.material`` indexes ``roles``.
        roles: material role of each slot (e.g. ``"body"``, ``"label"``, ``"glass"``); the
            material sampler (:mod:`catpose.data.synth.materials`) turns roles into materials.
        symmetric: rotationally symmetric about +y (bottle, cup without handle).
        mug: a cup with a handle.
        variant: the family's sub-type (e.g. ``"wine"``, ``"office"``), for reports.
        instance_seed: the seed the instance was drawn from (-1 for a user mesh).
        features: the optional parts and part styles the instance has (e.g.
            ``"handle:d"``, ``"rim"``, ``"tread"``, ``"heel"``, ``"spine:round"``,
            ``"spiral"``, ``"hinge:barrels"``), for tests and reports.
    """

    category: str
    mesh: Mesh
    roles: tuple[str, ...]
    symmetric: bool = False
    mug: bool = False
    variant: str = ""
    instance_seed: int = -1
    features: tuple[str, ...] = ()

    @property
    def box_center(self) -> np.ndarray:
        """(3,) centre of the tight box in the object frame."""
        lo, hi = self.mesh.bounds
        return (lo + hi) / 2.0

    @property
    def box_scale(self) -> np.ndarray:
        """(3,) side lengths [sx, sy, sz] of the tight box (sy = height), metres."""
        lo, hi = self.mesh.bounds
        return hi - lo

    @property
    def radius(self) -> float:
        """Radius of the sphere about ``box_center`` enclosing the box."""
        return float(np.linalg.norm(self.box_scale) / 2.0)


class _Builder:
    """Collects parts and their material roles."""

    def __init__(self) -> None:
        self.parts: list[Mesh] = []
        self.roles: list[str] = []
        self.features: list[str] = []

    def slot(self, role: str) -> int:
        if role not in self.roles:
            self.roles.append(role)
        return self.roles.index(role)

    def add(self, mesh: Mesh) -> None:
        self.parts.append(mesh)

    def build(self, category: str, variant: str, seed: int, symmetric=False, mug=False,
              rest_on_ground: bool = True) -> ObjectModel:
        mesh = merge(self.parts)
        if rest_on_ground:
            mesh = mesh.translated([0.0, -float(mesh.positions[:, 1].min()), 0.0])
        return ObjectModel(category, mesh, tuple(self.roles), symmetric, mug, variant, seed, tuple(self.features))


def _u(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(rng.uniform(lo, hi))


# ---------------------------------------------------------------- bottle


def make_bottle(rng: np.random.Generator, seed: int = -1) -> ObjectModel:
    """Lathe profile: body (straight, waisted or tapered), shoulder, neck, cap; a label band."""
    variant = str(rng.choice(["wine", "water", "jar", "sauce", "sport"]))
    H = _u(rng, 0.16, 0.34) if variant in ("wine", "water", "sport") else _u(rng, 0.10, 0.22)
    R = _u(rng, 0.028, 0.048) if variant != "jar" else _u(rng, 0.035, 0.06)
    neck_r = {"wine": 0.33, "water": 0.38, "jar": 0.8, "sauce": 0.35, "sport": 0.55}[variant] * R
    neck_r *= _u(rng, 0.85, 1.15)
    shoulder = {"wine": 0.62, "water": 0.72, "jar": 0.88, "sauce": 0.55, "sport": 0.78}[variant] + _u(rng, -0.05, 0.05)
    neck_top = {"wine": 0.93, "water": 0.9, "jar": 0.95, "sauce": 0.9, "sport": 0.88}[variant]
    waist = _u(rng, 0.0, 0.12) if variant in ("water", "sport") else 0.0
    taper = _u(rng, -0.1, 0.1) if variant in ("sauce", "jar") else 0.0
    cap_h = (1.0 - neck_top) * H
    y = np.linspace(0.0, 1.0, 48)

    def radius(yy: np.ndarray) -> np.ndarray:
        body = R * (1.0 + taper * (yy / shoulder - 0.5) - waist * np.sin(np.pi * np.clip(yy / shoulder, 0, 1)) ** 2)
        t = np.clip((yy - shoulder) / max(neck_top - 0.02 - shoulder, 1e-3), 0.0, 1.0)
        blend = (1 - np.cos(np.pi * t)) / 2 if variant != "wine" else t ** 0.6
        return body * (1 - blend) + neck_r * blend

    yb = y * neck_top * H
    rb = radius(y * neck_top)
    fillet = min(0.006, 0.15 * R)
    b = _Builder()
    body = b.slot("glass" if variant in ("wine", "water", "sport") and rng.random() < 0.6 else "body")
    prof_r = np.concatenate([[0.0, rb[0] - fillet], rb[1:]])
    prof_y = np.concatenate([[0.0, 0.0], yb[1:]])
    b.add(lathe(prof_r, prof_y, body, 40))
    cap = b.slot("cap")
    cap_r = neck_r * _u(rng, 1.05, 1.25)
    b.add(cylinder(cap_r, cap_h, cap, 24, y0=neck_top * H - 0.15 * cap_h))
    if rng.random() < 0.85:
        l0, l1 = sorted(rng.uniform(0.08, shoulder * 0.95, 2))
        if l1 - l0 < 0.15:
            l0, l1 = 0.12, max(0.3, shoulder * 0.85)
        yl = np.linspace(l0, l1, 12)
        b.add(lathe(radius(yl) * 1.01 + 0.0005, yl * H, b.slot("label"), 40))
    return b.build("bottle", variant, seed, symmetric=True)


# ---------------------------------------------------------------- cup / mug


def make_cup(rng: np.random.Generator, seed: int = -1) -> ObjectModel:
    """Lathe cup with wall thickness and foot; half of them have a handle on +x (a mug)."""
    variant = str(rng.choice(["mug", "mug", "tumbler", "paper", "espresso", "bowl_cup"]))
    has_handle = variant in ("mug", "espresso") or (variant == "tumbler" and rng.random() < 0.3)
    if variant == "espresso":
        H, Rt = _u(rng, 0.05, 0.07), _u(rng, 0.028, 0.037)
    elif variant == "bowl_cup":
        H, Rt = _u(rng, 0.06, 0.08), _u(rng, 0.05, 0.065)
    else:
        H, Rt = _u(rng, 0.075, 0.14), _u(rng, 0.035, 0.052)
    taper = {"mug": _u(rng, 0.85, 1.05), "tumbler": _u(rng, 0.7, 0.9), "paper": _u(rng, 0.65, 0.8),
             "espresso": _u(rng, 0.75, 0.95), "bowl_cup": _u(rng, 0.5, 0.7)}[variant]
    Rb = Rt * taper
    bulge = _u(rng, -0.05, 0.1) * Rt if variant in ("mug", "bowl_cup", "espresso") else 0.0
    wall = _u(rng, 0.002, 0.006) if variant != "paper" else 0.0012
    base = _u(rng, 0.004, 0.012)
    t = np.linspace(0, 1, 20)
    r_out = Rb + (Rt - Rb) * t + bulge * np.sin(np.pi * t)
    y_out = H * t
    r_in = np.maximum(r_out - wall, 1e-3)[::-1]
    y_in = np.clip(y_out[::-1], base, None)
    prof_r = np.concatenate([[0.0, Rb * 0.93, Rb * 0.93], r_out, [r_out[-1] - wall / 2], r_in, [0.0]])
    prof_y = np.concatenate([[0.0, 0.0, 0.0], y_out, [H + wall * 0.3], y_in, [base]])
    b = _Builder()
    body = b.slot("ceramic" if variant != "paper" else "paper")
    b.add(lathe(prof_r, prof_y, body, 40))
    if variant == "paper" and rng.random() < 0.7:
        # Lid
        lid = b.slot("lid")
        b.add(lathe([0.0, Rt + 0.003, Rt + 0.003, Rt * 0.8, 0.0],
                    [H, H, H + 0.008, H + 0.012, H + 0.014], lid, 40))
    if variant in ("mug", "tumbler", "bowl_cup", "espresso") and rng.random() < 0.35:
        # A rolled rim: a bead round the lip.
        rim_r = max(wall * _u(rng, 0.6, 1.0), 0.0015)
        lip = float(r_out[-1] - wall / 2)
        b.add(torus(lip, rim_r, body, 40, 8).transformed(rotation_z(np.pi / 2), [0.0, H, 0.0]))
        b.features.append("rim")
    if has_handle:
        slot = b.slot("ceramic" if variant != "paper" else "paper")
        style = str(rng.choice(["round", "square", "d", "ear"]))
        b.features.append(f"handle:{style}")
        y_top = H * _u(rng, 0.7, 0.85)
        y_bot = H * (_u(rng, 0.15, 0.35) if style != "ear" else _u(rng, 0.4, 0.55))
        reach = _u(rng, 0.018, 0.035) * (H / 0.1) ** 0.5 * (0.7 if style == "ear" else 1.0)
        thick = _u(rng, 0.004, 0.008)
        squareness = {"round": _u(rng, 0.0, 0.3), "square": _u(rng, 0.7, 1.0), "d": 0.5, "ear": _u(rng, 0.0, 0.5)}[style]
        s = np.linspace(0.0, 1.0, 20)
        ang = np.pi * s
        ys = (y_top + y_bot) / 2 + (y_top - y_bot) / 2 * np.cos(ang)
        bulge_x = np.sin(ang)
        bulge_x = bulge_x ** (1.0 - 0.7 * squareness)
        if style == "d":  # a straight outer side: the handle of a D
            bulge_x = np.clip(1.6 * bulge_x, 0.0, 1.0)
        r_wall = Rb + (Rt - Rb) * ys / H + bulge * np.sin(np.pi * ys / H)
        xs = r_wall - thick + (reach + thick) * bulge_x
        b.add(tube(np.stack([xs, ys, np.zeros_like(xs)], -1), thick, slot, 10))
    return b.build("cup", variant, seed, symmetric=not has_handle, mug=has_handle)


# ---------------------------------------------------------------- book


def make_book(rng: np.random.Generator, seed: int = -1) -> ObjectModel:
    """Hard/soft cover with a spine and an inset page block; lying flat or standing."""
    variant = str(rng.choice(["hardcover", "paperback", "notebook"]))
    W, L = _u(rng, 0.12, 0.22), _u(rng, 0.17, 0.30)
    T = _u(rng, 0.008, 0.06) if variant != "notebook" else _u(rng, 0.005, 0.015)
    c = _u(rng, 0.0015, 0.004) if variant == "hardcover" else 0.0008
    inset = _u(rng, 0.002, 0.006) if variant == "hardcover" else 0.0003
    b = _Builder()
    cover, back = b.slot("cover"), b.slot("cover_back")
    pages = b.slot("pages")
    r = min(0.0015, c * 0.45)
    b.add(rounded_box([W, c, L], r, cover, center=[0, T - c / 2, 0]))
    b.add(rounded_box([W, c, L], r, back, center=[0, c / 2, 0]))
    b.add(rounded_box([c * 1.5, T, L], r, back, center=[-W / 2 + c * 0.75, T / 2, 0]))
    pw, pl = W - c * 1.5 - inset, L - 2 * inset
    b.add(rounded_box([pw, T - 2 * c + 1e-4, pl], 0.0005, pages,
                      center=[-W / 2 + c * 1.5 + pw / 2, T / 2, 0]))
    if variant == "hardcover" and rng.random() < 0.6:
        # A rounded spine: a half-elliptic bulge along the spine edge.
        bulge = _u(rng, 0.2, 0.45)
        spine = segment([0.0, T / 2, -L / 2 + c * 0.2], [0.0, T / 2, L / 2 - c * 0.2], T / 2, back, 16)
        b.add(spine.scaled([bulge, 1.0, 1.0]).translated([-W / 2 + c * 1.5, 0.0, 0.0]))
        b.features.append("spine:round")
    elif variant == "notebook" and rng.random() < 0.5:
        # Spiral binding: wire loops round the spine edge.
        wire = b.slot("metal")
        n_loops = int(L / _u(rng, 0.007, 0.012))
        for j in range(n_loops):
            z = -L / 2 + (j + 0.5) * L / n_loops
            b.add(torus(T * 0.65, 0.0007, wire, 12, 4).transformed(rotation_y(np.pi / 2), [-W / 2 + T * 0.3, T / 2, z]))
        b.features.append("spiral")
    standing = rng.random() < 0.3
    model = b.build("book", variant + ("_standing" if standing else ""), seed)
    if standing:
        mesh = model.mesh.transformed(rotation_x(np.pi / 2))
        mesh = mesh.translated([0, -float(mesh.positions[:, 1].min()), 0])
        model = ObjectModel("book", mesh, model.roles, False, False, model.variant, seed, model.features)
    return model


# ---------------------------------------------------------------- cereal box


def make_cereal_box(rng: np.random.Generator, seed: int = -1) -> ObjectModel:
    """A printed carton with slightly rounded edges; upright, lying or a tall tub-like pack."""
    variant = str(rng.choice(["upright", "upright", "wide", "slim"]))
    if variant == "wide":
        W, H, D = _u(rng, 0.25, 0.34), _u(rng, 0.22, 0.30), _u(rng, 0.06, 0.10)
    elif variant == "slim":
        W, H, D = _u(rng, 0.12, 0.18), _u(rng, 0.22, 0.32), _u(rng, 0.04, 0.07)
    else:
        W, H, D = _u(rng, 0.17, 0.26), _u(rng, 0.26, 0.38), _u(rng, 0.05, 0.09)
    b = _Builder()
    front, back, side = b.slot("print_front"), b.slot("print_back"), b.slot("print_side")
    r = _u(rng, 0.001, 0.006)
    b.add(rounded_box([W, H, D], r, center=[0, H / 2, 0], face_materials=[side, side, side, side, back, front]))
    if rng.random() < 0.4:  # top flap seam
        b.add(rounded_box([W * 0.999, 0.004, D * 0.6], 0.0015, side, center=[0, H + 0.002, 0]))
    return b.build("cereal_box", variant, seed)


# ---------------------------------------------------------------- laptop


def make_laptop(rng: np.random.Generator, seed: int = -1) -> ObjectModel:
    """Base with keyboard and trackpad + a screen hinged at the back at a random opening angle."""
    W, D = _u(rng, 0.28, 0.40), _u(rng, 0.19, 0.28)
    tb = _u(rng, 0.010, 0.024)
    ts = _u(rng, 0.005, 0.011)
    Ds = D * _u(rng, 0.92, 1.0)
    opening = np.deg2rad(_u(rng, 85.0, 140.0))
    b = _Builder()
    shell = b.slot("body")
    keys = b.slot("keyboard")
    screen = b.slot("screen")
    rb = min(_u(rng, 0.002, 0.008), tb * 0.45)
    b.add(rounded_box([W, tb, D], rb, shell, center=[0, tb / 2, 0]))
    kw, kd = W * _u(rng, 0.82, 0.92), D * _u(rng, 0.38, 0.48)
    kz = -D / 2 + 0.02 + kd / 2
    b.add(rounded_box([kw, 0.0012, kd], 0.0004, keys, center=[0, tb + 0.0004, kz]))
    pad_w, pad_d = W * _u(rng, 0.28, 0.42), D * _u(rng, 0.25, 0.33)
    pad_z = min(kz + kd / 2 + 0.01 + pad_d / 2, D / 2 - pad_d / 2 - 0.008)
    b.add(rounded_box([pad_w, 0.0008, pad_d], 0.0003, shell, center=[0, tb + 0.0002, pad_z]))
    # Screen panel, built upright with its display face on +z at z = 0, then tilted back.
    lid = merge([
        rounded_box([W, Ds, ts], min(rb, ts * 0.45), shell, center=[0, Ds / 2, -ts / 2]),
        rounded_box([W * _u(rng, 0.9, 0.96), Ds * _u(rng, 0.82, 0.9), 0.0008], 0.0002, screen,
                    center=[0, Ds * 0.52, 0.0003]),
    ])
    tilt = opening - np.pi / 2
    lid = lid.transformed(rotation_x(-tilt), [0.0, tb, -D / 2 + ts])
    b.add(lid)
    hinge = str(rng.choice(["bar", "barrels", "flush"]))
    b.features.append(f"hinge:{hinge}")
    hz = -D / 2 + ts * 0.5
    if hinge == "bar":
        b.add(segment([-W * 0.4, tb, hz], [W * 0.4, tb, hz], tb * 0.35, shell))
    elif hinge == "barrels":  # two hinge barrels near the sides
        hw, hr = W * _u(rng, 0.06, 0.12), tb * _u(rng, 0.4, 0.55)
        slot = b.slot("metal") if rng.random() < 0.4 else shell
        for x in (-W * 0.36, W * 0.36):
            b.add(segment([x - hw / 2, tb, hz], [x + hw / 2, tb, hz], hr, slot, 12))
    return b.build("laptop", f"open{int(np.rad2deg(opening))}", seed)


# ---------------------------------------------------------------- chair


def _chair_legs(b: _Builder, rng, W, D, hs, style: str) -> None:
    leg = b.slot("legs")
    if style == "pedestal":
        b.add(cylinder(_u(rng, 0.018, 0.03), hs - 0.08, leg, 16, y0=0.08))
        n = 5
        reach = _u(rng, 0.26, 0.34)
        for k in range(n):
            a = 2 * np.pi * k / n + np.pi / n
            end = np.array([reach * np.sin(a), 0.05, reach * np.cos(a)])
            b.add(segment([0, 0.085, 0], end, 0.016, leg, 8))
            b.add(cylinder(0.022, 0.035, b.slot("caster"), 10, y0=0.0).translated([end[0], 0, end[2]]))
        return
    r_leg = _u(rng, 0.012, 0.025)
    splay = _u(rng, 0.0, 0.05) if style != "sled" else 0.0
    top_h = hs - 0.02
    pts = [(sx, sz) for sx in (-1, 1) for sz in (-1, 1)]
    inset = _u(rng, 0.02, 0.05)
    feet = []
    for sx, sz in pts:
        top = np.array([sx * (W / 2 - inset), top_h, sz * (D / 2 - inset)])
        foot = top + np.array([sx * splay, -top_h, sz * splay])
        feet.append(foot)
        if style == "square":
            b.add(rounded_box([2 * r_leg, top_h, 2 * r_leg], 0.002, leg,
                              center=[top[0], top_h / 2, top[2]]))
        else:
            b.add(tube([top, foot], [r_leg, r_leg * _u(rng, 0.6, 1.0)], leg, 10))
    if style == "sled":
        for sx in (-1, 1):
            b.add(segment(feet[0 if sx < 0 else 2] * [1, 0, 1] + [0, r_leg, 0],
                          feet[1 if sx < 0 else 3] * [1, 0, 1] + [0, r_leg, 0], r_leg, leg))
    elif rng.random() < 0.5:  # stretchers
        y = _u(rng, 0.1, 0.2)
        for i, j in ((0, 1), (2, 3), (0, 2)):
            a, c = feet[i].copy(), feet[j].copy()
            a[1] = c[1] = y
            b.add(segment(a, c, r_leg * 0.55, leg, 8))


def _make_armchair(rng: np.random.Generator, seed: int) -> ObjectModel:
    """An upholstered armchair: cushion seat on a plinth or short legs, box arms, a thick back."""
    W, D = _u(rng, 0.6, 0.85), _u(rng, 0.6, 0.8)
    hs, ts = _u(rng, 0.38, 0.46), _u(rng, 0.1, 0.18)
    arm_w, arm_h = _u(rng, 0.07, 0.16), _u(rng, 0.55, 0.68)
    tb, top = _u(rng, 0.1, 0.2), _u(rng, 0.75, 0.98)
    r = _u(rng, 0.01, 0.04)
    b = _Builder()
    fabric, legs = b.slot("seat"), b.slot("legs")
    base_h = hs - ts
    plinth = rng.random() < 0.5
    if plinth:
        b.add(rounded_box([W, base_h, D], min(r, base_h / 3), fabric, center=[0, base_h / 2, 0]))
    else:
        leg_h = _u(rng, 0.08, 0.16)
        b.add(rounded_box([W, base_h - leg_h, D], min(r, (base_h - leg_h) / 3), fabric,
                          center=[0, leg_h + (base_h - leg_h) / 2, 0]))
        for sx in (-1, 1):
            for sz in (-1, 1):
                b.add(tube([[sx * (W / 2 - 0.05), leg_h, sz * (D / 2 - 0.05)],
                            [sx * (W / 2 - 0.04), 0.0, sz * (D / 2 - 0.04)]], [0.02, 0.012], legs, 8))
    b.add(rounded_box([W - 2 * arm_w, ts, D - tb], min(r * 1.5, ts / 3), fabric, center=[0, hs - ts / 2, tb / 2]))
    for sx in (-1, 1):
        b.add(rounded_box([arm_w, arm_h - base_h, D], min(r, arm_w / 3), fabric,
                          center=[sx * (W / 2 - arm_w / 2), base_h + (arm_h - base_h) / 2, 0]))
    lean = np.deg2rad(_u(rng, 0.0, 10.0))
    back = rounded_box([W - 2 * arm_w * _u(rng, 0.0, 1.0), top - base_h, tb], min(r * 1.5, tb / 3), fabric,
                       center=[0, (top - base_h) / 2, 0])
    b.add(back.transformed(rotation_x(-lean), [0, base_h, -D / 2 + tb / 2]))
    return b.build("chair", "armchair" + ("_plinth" if plinth else "_legs"), seed)


def make_chair(rng: np.random.Generator, seed: int = -1) -> ObjectModel:
    """Seat + back (panel, slats or spindles) + legs (4 straight/square/splayed, sled, 5-star),
    or an upholstered armchair (15 %)."""
    if rng.random() < 0.15:
        return _make_armchair(rng, seed)
    style = str(rng.choice(["round", "square", "sled", "pedestal"]))
    back_style = str(rng.choice(["panel", "slats", "spindles"])) if style != "pedestal" else "cushion"
    W, D = _u(rng, 0.38, 0.55), _u(rng, 0.38, 0.52)
    hs = _u(rng, 0.40, 0.52)
    ts = _u(rng, 0.02, 0.05) if style != "pedestal" else _u(rng, 0.06, 0.10)
    hb = _u(rng, 0.30, 0.52)
    lean = np.deg2rad(_u(rng, 2.0, 15.0))
    b = _Builder()
    seat = b.slot("seat")
    frame = b.slot("frame")
    b.add(rounded_box([W, ts, D], min(_u(rng, 0.005, 0.03), ts * 0.45), seat, center=[0, hs - ts / 2, 0]))
    _chair_legs(b, rng, W, D, hs - ts, style)
    z_back = -D / 2 + 0.02
    if back_style in ("panel", "cushion"):
        tb = _u(rng, 0.015, 0.03) if back_style == "panel" else _u(rng, 0.05, 0.09)
        wb = W * (_u(rng, 0.85, 1.0) if back_style == "panel" else _u(rng, 0.75, 0.95))
        panel = rounded_box([wb, hb, tb], min(0.02, tb * 0.45), seat if back_style == "cushion" else frame,
                            center=[0, hb / 2, 0])
        if back_style == "cushion":
            b.add(segment([0, hs - ts, z_back - 0.05], [0, hs + 0.05, z_back - 0.05], 0.015, b.slot("legs")))
        b.add(panel.transformed(rotation_x(-lean), [0, hs, z_back]))
    else:
        post_r = _u(rng, 0.01, 0.02)
        for sx in (-1, 1):
            base = np.array([sx * (W / 2 - 0.03), hs - ts, z_back])
            top = base + np.array([0, hb + ts, -np.tan(lean) * (hb + ts)])
            b.add(segment(base, top, post_r, frame))
        n = int(rng.integers(2, 5)) if back_style == "slats" else int(rng.integers(4, 9))
        for k in range(n):
            if back_style == "slats":
                f = 0.35 + 0.6 * k / max(n - 1, 1)
                hh = hb * f
                slat_h = _u(rng, 0.03, 0.07)
                slat = rounded_box([W - 0.06, slat_h, 0.015], 0.004, frame, center=[0, 0, 0])
                b.add(slat.transformed(rotation_x(-lean), [0, hs + hh - slat_h / 2, z_back - np.tan(lean) * hh]))
            else:
                x = -(W / 2 - 0.03) + (W - 0.06) * (k + 1) / (n + 1)
                b.add(segment([x, hs, z_back], [x, hs + hb * 0.9, z_back - np.tan(lean) * hb * 0.9],
                              post_r * 0.5, frame, 8))
        if back_style == "spindles":
            top = hs + hb * 0.92
            b.add(rounded_box([W - 0.03, 0.05, 0.02], 0.006, frame, center=[0, 0, 0])
                  .transformed(rotation_x(-lean), [0, top, z_back - np.tan(lean) * hb * 0.92]))
    if rng.random() < 0.3:  # armrests
        arm_h = _u(rng, 0.18, 0.25)
        for sx in (-1, 1):
            x = sx * (W / 2 + 0.01)
            b.add(segment([x, hs - ts / 2, D * 0.3], [x, hs + arm_h, D * 0.25], 0.012, frame))
            b.add(rounded_box([0.05, 0.025, D * 0.75], 0.008, frame, center=[x, hs + arm_h, -D * 0.05]))
    return b.build("chair", f"{style}_{back_style}", seed)


# ---------------------------------------------------------------- camera


def make_camera(rng: np.random.Generator, seed: int = -1) -> ObjectModel:
    """Body + lens barrel (rings, glass) + grip + top details; DSLR, mirrorless or compact."""
    variant = str(rng.choice(["dslr", "mirrorless", "compact", "instant"]))
    if variant == "dslr":
        W, H, D = _u(rng, 0.12, 0.155), _u(rng, 0.08, 0.105), _u(rng, 0.06, 0.08)
        Rl, Ll = _u(rng, 0.03, 0.042), _u(rng, 0.05, 0.13)
    elif variant == "mirrorless":
        W, H, D = _u(rng, 0.11, 0.135), _u(rng, 0.065, 0.085), _u(rng, 0.035, 0.05)
        Rl, Ll = _u(rng, 0.025, 0.035), _u(rng, 0.03, 0.10)
    elif variant == "compact":
        W, H, D = _u(rng, 0.09, 0.115), _u(rng, 0.055, 0.07), _u(rng, 0.025, 0.04)
        Rl, Ll = _u(rng, 0.015, 0.024), _u(rng, 0.005, 0.03)
    else:
        W, H, D = _u(rng, 0.10, 0.13), _u(rng, 0.09, 0.12), _u(rng, 0.06, 0.09)
        Rl, Ll = _u(rng, 0.022, 0.03), _u(rng, 0.01, 0.025)
    b = _Builder()
    body, trim = b.slot("body"), b.slot("trim")
    metal, glass = b.slot("metal"), b.slot("lens_glass")
    b.add(rounded_box([W, H, D], _u(rng, 0.003, 0.012), body, center=[0, H / 2, 0]))
    lx = _u(rng, -0.1, 0.15) * W if variant != "instant" else 0.0
    ly = H * (_u(rng, 0.42, 0.5) if variant != "instant" else _u(rng, 0.35, 0.5))
    # Lens barrel along +z: rings of varying radius.
    n_rings = int(rng.integers(2, 5))
    cuts = np.sort(rng.uniform(0.1, 0.9, n_rings - 1))
    edges = np.concatenate([[0.0], cuts, [1.0]]) * Ll
    barrel = []
    for k in range(n_rings):
        rr = Rl * _u(rng, 0.85, 1.05) if k else Rl * 1.02
        slot = metal if k % 2 else trim
        barrel.append(cylinder(rr, edges[k + 1] - edges[k] + 1e-4, slot, 28, y0=edges[k]))
    barrel.append(disc(Rl * 0.8, Ll + 0.0015, True, glass, 28))
    b.add(merge(barrel).transformed(Y_TO_Z, [lx, ly, D / 2 - 0.001]))
    if variant in ("dslr", "mirrorless"):
        gw, gd = W * _u(rng, 0.18, 0.26), _u(rng, 0.012, 0.03)
        b.add(rounded_box([gw, H * 0.9, D + gd], _u(rng, 0.006, 0.012), trim,
                          center=[-W / 2 + gw / 2 - 0.002, H * 0.45, gd / 2]))
    if variant == "dslr" or (variant == "mirrorless" and rng.random() < 0.5):
        pw, ph = W * _u(rng, 0.3, 0.42), H * _u(rng, 0.18, 0.3)
        b.add(rounded_box([pw, ph, D * 0.7], 0.006, body, center=[lx, H + ph / 2 - 0.003, -D * 0.1]))
    if variant == "compact" or variant == "instant":
        b.add(rounded_box([W * 0.18, H * 0.12, 0.002], 0.0008, glass, center=[W * 0.3, H * 0.82, D / 2 + 0.0008]))
    # shutter button and dial
    b.add(cylinder(_u(rng, 0.004, 0.007), 0.005, metal, 12, y0=H - 0.001).translated([-W * 0.36, 0, D * 0.15]))
    if rng.random() < 0.7:
        b.add(cylinder(_u(rng, 0.008, 0.013), 0.006, trim, 16, y0=H - 0.001).translated([W * 0.3, 0, -D * 0.1]))
    return b.build("camera", variant, seed)


# ---------------------------------------------------------------- shoe


def make_shoe(rng: np.random.Generator, seed: int = -1) -> ObjectModel:
    """A lofted upper over a wider sole, toe spring, a collar opening and laces (toe = +z)."""
    variant = str(rng.choice(["sneaker", "sneaker", "runner", "boot", "loafer"]))
    L = _u(rng, 0.22, 0.31)
    Wf = L * _u(rng, 0.33, 0.42)
    h_collar = L * {"sneaker": _u(rng, 0.28, 0.4), "runner": _u(rng, 0.26, 0.34),
                    "boot": _u(rng, 0.5, 0.75), "loafer": _u(rng, 0.22, 0.28)}[variant]
    h_toe = L * _u(rng, 0.12, 0.17)
    sole_t = L * (_u(rng, 0.05, 0.11) if variant != "loafer" else _u(rng, 0.03, 0.05))
    spring = L * _u(rng, 0.0, 0.06)
    K, S = 30, 28
    t = 0.5 - 0.5 * np.cos(np.pi * np.linspace(0.0, 1.0, K))  # dense at heel and toe
    ball = _u(rng, 0.62, 0.75)
    r_heel, r_toe = _u(rng, 0.1, 0.16), _u(rng, 0.14, 0.24)
    f_heel = np.sqrt(np.clip(1 - ((r_heel - np.minimum(t, r_heel)) / r_heel) ** 2, 0, 1))
    f_toe = np.sqrt(np.clip(1 - ((np.maximum(t, 1 - r_toe) - (1 - r_toe)) / r_toe) ** 2, 0, 1))
    f_heel[0], f_toe[-1] = 0.02, 0.02
    half_w = Wf / 2 * (0.7 + 0.3 * np.exp(-((t - ball) / 0.28) ** 2)) * f_heel * f_toe
    collar_end = _u(rng, 0.3, 0.45)
    rise = np.clip((collar_end + 0.25 - t) / 0.3, 0, 1)
    h = h_toe + (h_collar - h_toe) * (3 * rise ** 2 - 2 * rise ** 3)
    h = h * (0.3 + 0.7 * f_toe ** 0.7)
    lift = spring * np.clip((t - 0.75) / 0.25, 0, 1) ** 2
    z = -L / 2 + L * t
    th = np.linspace(0.0, 2 * np.pi, S, endpoint=False)
    c, s = np.cos(th), np.sin(th)
    xs = np.sign(c) * np.abs(c) ** 0.7
    ys = np.where(s > 0, np.abs(s) ** 0.8, 0.0)
    rings_up = np.stack([half_w[:, None] * xs[None], sole_t * 0.8 + lift[:, None] + h[:, None] * ys[None],
                         np.broadcast_to(z[:, None], (K, S))], -1)
    b = _Builder()
    upper, sole, lining = b.slot("upper"), b.slot("sole"), b.slot("lining")
    b.add(loft(rings_up, upper))
    xs_sole = np.sign(c) * np.abs(c) ** 0.25
    ys_sole = np.where(s > 0, 1.0, 0.0)
    rings_sole = np.stack([half_w[:, None] * 1.06 * xs_sole[None] + 0.0, lift[:, None] + sole_t * ys_sole[None],
                           np.broadcast_to(z[:, None], (K, S))], -1)
    rings_sole[:, :, 2] *= 1.02
    b.add(loft(rings_sole, sole))
    # Collar opening: a dark oval on top of the heel region.
    zc = -L / 2 + L * collar_end * 0.5
    k = int(np.argmin(np.abs(z - zc)))
    top_y = float(rings_up[k, :, 1].max())
    open_disc = disc(1.0, 0.0, True, lining, 24).scaled([half_w[k] * 0.72, 1.0, L * collar_end * 0.4])
    b.add(open_disc.translated([0.0, top_y + 0.001, zc]))
    if variant in ("sneaker", "runner", "boot") and rng.random() < 0.5:
        # Tread: ridges across the outsole.
        pitch = _u(rng, 0.012, 0.025)
        depth = _u(rng, 0.002, 0.005)
        for zz in np.arange(-L / 2 + pitch, L / 2 - pitch / 2, pitch):
            kk = int(np.argmin(np.abs(z - zz)))
            b.add(rounded_box([2 * half_w[kk] * 0.9, depth, pitch * 0.45], depth * 0.3, sole,
                              center=[0.0, lift[kk] - depth / 2, zz]))
        b.features.append("tread")
    if variant in ("boot", "loafer") and rng.random() < 0.6:
        # A heel block under the back of the sole.
        hh, hl = L * _u(rng, 0.03, 0.09), L * _u(rng, 0.18, 0.28)
        kk = int(np.argmin(np.abs(z - (-L / 2 + hl / 2))))
        b.add(rounded_box([2 * half_w[kk] * 0.95, hh, hl], min(0.003, hh / 3), sole,
                          center=[0.0, -hh / 2, -L / 2 + hl / 2 + 0.003]))
        b.features.append("heel")
    if variant in ("sneaker", "runner", "boot"):
        lace = b.slot("laces")
        n_l = int(rng.integers(3, 7))
        for j in range(n_l):
            tj = collar_end + 0.05 + (0.72 - collar_end) * j / max(n_l - 1, 1)
            kk = int(np.argmin(np.abs(t - tj)))
            ring = rings_up[kk]
            top = ring[ring[:, 1] > ring[:, 1].max() - 0.3 * h[kk]]
            xl = half_w[kk] * 0.45
            yl = float(top[:, 1].max()) + 0.002
            b.add(segment([-xl, yl - 0.004, z[kk]], [xl, yl - 0.004, z[kk] + 0.004], 0.0025, lace, 6))
    return b.build("shoe", variant, seed)


# ---------------------------------------------------------------- bike


def _wheel(b: _Builder, center, R, tyre_r, rng) -> None:
    tyre, rim = b.slot("tyre"), b.slot("metal")
    b.add(torus(R - tyre_r, tyre_r, tyre, 40, 10).translated(center))
    b.add(torus(R - 2.2 * tyre_r, tyre_r * 0.45, rim, 40, 6).translated(center))
    n = int(rng.choice([12, 16, 24, 32]))
    a = 2 * np.pi * np.arange(n) / n
    for k in range(n):
        hub = np.array([0.03 * (1 if k % 2 else -1), 0.0, 0.0])
        end = np.array([0.0, np.sin(a[k]), np.cos(a[k])]) * (R - 2.2 * tyre_r)
        b.add(segment(np.asarray(center) + hub, np.asarray(center) + end, 0.0012, rim, 4))
    b.add(segment(np.asarray(center) - [0.05, 0, 0], np.asarray(center) + [0.05, 0, 0], 0.018, rim, 10))


def make_bike(rng: np.random.Generator, seed: int = -1) -> ObjectModel:
    """Diamond/step-through/BMX-like frame tubes + two wheels + fork + handlebar + saddle."""
    variant = str(rng.choice(["road", "mountain", "city", "bmx"]))
    R = {"road": _u(rng, 0.33, 0.35), "mountain": _u(rng, 0.33, 0.37), "city": _u(rng, 0.32, 0.35),
         "bmx": _u(rng, 0.24, 0.26)}[variant]
    tyre_r = {"road": 0.013, "mountain": 0.028, "city": 0.02, "bmx": 0.026}[variant] * _u(rng, 0.85, 1.15)
    wb = {"road": _u(rng, 0.97, 1.02), "mountain": _u(rng, 1.05, 1.2), "city": _u(rng, 1.02, 1.12),
          "bmx": _u(rng, 0.85, 0.95)}[variant]
    b = _Builder()
    frame = b.slot("frame")
    rear = np.array([0.0, R, -wb / 2])
    front = np.array([0.0, R, wb / 2])
    chainstay = _u(rng, 0.40, 0.46) if variant != "bmx" else 0.36
    bb = np.array([0.0, R - _u(rng, 0.04, 0.08), rear[2] + chainstay])
    seat_len = {"road": _u(rng, 0.48, 0.58), "mountain": _u(rng, 0.38, 0.48), "city": _u(rng, 0.45, 0.55),
                "bmx": 0.22}[variant]
    sa = np.deg2rad(_u(rng, 70.0, 75.0))
    seat_top = bb + seat_len * np.array([0.0, np.sin(sa), -np.cos(sa)])
    ha = np.deg2rad(_u(rng, 68.0, 74.0))
    fork_dir = np.array([0.0, np.sin(ha), -np.cos(ha)])
    fork_len = R + _u(rng, 0.02, 0.08)
    head_bot = front + fork_len * fork_dir
    head_top = head_bot + _u(rng, 0.1, 0.2) * fork_dir
    tube_r = _u(rng, 0.013, 0.025)
    b.add(segment(bb, seat_top, tube_r, frame))
    b.add(segment(bb, head_bot, tube_r * 1.1, frame))
    b.add(segment(head_bot, head_top, tube_r * 1.2, frame))
    if variant == "city" and rng.random() < 0.6:  # step-through
        mid = bb + 0.35 * (seat_top - bb)
        b.add(tube([mid, mid + [0, 0.1, 0.25], head_bot + [0, 0.03, 0]], tube_r, frame))
    else:
        tt_start = seat_top - (seat_top - bb) * _u(rng, 0.03, 0.25)
        b.add(segment(tt_start, head_top - 0.02 * fork_dir, tube_r * 0.9, frame))
    for sx in (-1, 1):
        off = np.array([sx * 0.045, 0, 0])
        b.add(segment(rear + off, bb + off * 0.5, tube_r * 0.6, frame, 8))
        b.add(segment(rear + off, seat_top - (seat_top - bb) * 0.05 + off * 0.3, tube_r * 0.55, frame, 8))
        b.add(segment(front + off * 1.1, head_bot + off * 0.5, tube_r * 0.7, frame, 8))
    _wheel(b, rear, R, tyre_r, rng)
    _wheel(b, front, R, tyre_r, rng)
    # Seat post + saddle
    post_top = seat_top + _u(rng, 0.06, 0.2) * np.array([0.0, np.sin(sa), -np.cos(sa)])
    b.add(segment(seat_top, post_top, tube_r * 0.6, b.slot("metal")))
    saddle = b.slot("saddle")
    b.add(rounded_box([_u(rng, 0.12, 0.18), 0.045, _u(rng, 0.24, 0.3)], 0.02, saddle,
                      center=post_top + [0, 0.02, 0.02]))
    # Stem + handlebar
    stem_end = head_top + fork_dir * _u(rng, 0.02, 0.1) + np.array([0.0, 0.0, _u(rng, 0.06, 0.12)])
    b.add(segment(head_top, stem_end, tube_r * 0.8, b.slot("metal")))
    bar = b.slot("bar")
    half = {"road": _u(rng, 0.19, 0.22), "mountain": _u(rng, 0.3, 0.38), "city": _u(rng, 0.26, 0.32),
            "bmx": _u(rng, 0.3, 0.36)}[variant]
    if variant == "road":
        s = np.linspace(0, np.pi, 9)
        for sx in (-1, 1):
            drop = np.stack([np.full_like(s, sx * half), -0.06 * (1 - np.cos(s)), 0.07 * np.sin(s)], -1)
            b.add(tube(stem_end + drop, 0.012, bar, 8))
        b.add(segment(stem_end - [half, 0, 0], stem_end + [half, 0, 0], 0.012, bar))
    elif variant == "city":
        s = np.linspace(-1, 1, 15)
        path = np.stack([s * half, 0.05 * s ** 2, -0.12 * s ** 2], -1) + stem_end
        b.add(tube(path, 0.012, bar, 8))
    else:
        rise = 0.08 if variant == "bmx" else _u(rng, 0.0, 0.04)
        s = np.linspace(-1, 1, 11)
        path = np.stack([s * half, rise * np.abs(s) ** 0.5, np.zeros_like(s)], -1) + stem_end
        b.add(tube(path, 0.012, bar, 8))
    # Crank and pedals
    ca = _u(rng, 0, 2 * np.pi)
    crank = 0.17 * np.array([0.0, np.sin(ca), np.cos(ca)])
    for sx, sgn in ((-1, -1), (1, 1)):
        p0 = bb + [sx * 0.07, 0, 0]
        p1 = p0 + sgn * crank
        b.add(segment(p0, p1, 0.01, b.slot("metal"), 6))
        b.add(rounded_box([0.09, 0.02, 0.06], 0.005, b.slot("tyre"), center=p1 + [sx * 0.05, 0, 0]))
    b.add(cylinder(0.09, 0.006, b.slot("metal"), 24).transformed(Y_TO_X, bb + [0.05, 0, 0]))
    return b.build("bike", variant, seed)


#: Shape family of each category.
FAMILIES: dict[str, Callable[[np.random.Generator, int], ObjectModel]] = {
    "bike": make_bike,
    "book": make_book,
    "bottle": make_bottle,
    "camera": make_camera,
    "cereal_box": make_cereal_box,
    "chair": make_chair,
    "cup": make_cup,
    "laptop": make_laptop,
    "shoe": make_shoe,
}
assert set(FAMILIES) == set(CATEGORIES)


def make_object(category: str, instance_seed: int) -> ObjectModel:
    """Draw the instance ``instance_seed`` of ``category`` (deterministic in both).

    Example:
        >>> m = make_object("cup", 3)
        >>> m.box_scale.shape
        (3,)
    """
    if category not in FAMILIES:
        raise ValueError(f"unknown category {category!r}; expected one of {', '.join(CATEGORIES)}")
    rng = np.random.default_rng([int(instance_seed), CATEGORIES.index(category), 0x5EED])
    return FAMILIES[category](rng, int(instance_seed))


# ---------------------------------------------------------------- clutter (none of the nine)

#: Household-like clutter that belongs to none of the nine categories (unannotated distractors
#: and occluders): kinds chosen not to be mistaken for a category (no bowls, cans or vases,
#: which a cup or bottle could be).
CLUTTER_KINDS = ("plate", "fruit", "ball", "lamp", "plant", "remote", "tissue_box", "cone", "ring",
                 "blocks", "phone", "pen")


def _clutter_round(b: _Builder, rng: np.random.Generator, kind: str) -> None:
    """Round clutter: plate, fruit, ball, lamp, plant pot, cone, ring."""
    body = b.slot("body")
    if kind == "plate":
        R = _u(rng, 0.08, 0.14)
        t = _u(rng, 0.012, 0.025)
        b.add(lathe([0.0, R * 0.6, R * 0.62, R, R * 0.97, R * 0.6, 0.0],
                    [0.0, 0.0, t * 0.3, t, t, t * 0.35, t * 0.35], body, 40))
    elif kind == "fruit":
        R = _u(rng, 0.03, 0.05)
        b.add(sphere(R, b.slot("plant"), 20, 12, squash=_u(rng, 0.8, 1.1)))
        b.add(segment([0, 2 * R * 0.95, 0], [0.003, 2 * R * 0.95 + 0.012, 0], 0.002, b.slot("wood"), 5))
    elif kind == "ball":
        b.add(sphere(_u(rng, 0.03, 0.11), body, 24, 14))
    elif kind == "lamp":
        Rb, H, Rs = _u(rng, 0.05, 0.09), _u(rng, 0.25, 0.5), _u(rng, 0.08, 0.15)
        b.add(cylinder(Rb, 0.015, b.slot("metal"), 24))
        b.add(segment([0, 0.015, 0], [0, H, 0], 0.006, b.slot("metal"), 8))
        hs = Rs * _u(rng, 0.9, 1.4)
        b.add(lathe([Rs, Rs * _u(rng, 0.5, 0.8)], [H - hs * 0.3, H + hs * 0.7], body, 32))
    elif kind == "plant":
        Rp, Hp = _u(rng, 0.04, 0.09), _u(rng, 0.06, 0.14)
        b.add(lathe([0.0, Rp * 0.75, Rp, Rp * 1.05, 0.0], [0.0, 0.0, Hp, Hp, Hp * 0.9], body, 28))
        leaf = b.slot("plant")
        for _ in range(int(rng.integers(4, 9))):
            a, e = rng.uniform(0, 2 * np.pi), rng.uniform(0.3, 1.2)
            L = _u(rng, 0.5, 1.5) * Hp
            tip = np.array([np.cos(e) * np.sin(a) * L, Hp + np.sin(e) * L, np.cos(e) * np.cos(a) * L])
            b.add(tube([[0, Hp * 0.95, 0], tip * 0.5 + [0, Hp * 0.5 * 0.95, 0], tip],
                       [0.004, 0.012 * L / Hp, 0.002], leaf, 6))
    elif kind == "cone":
        R, H = _u(rng, 0.04, 0.12), _u(rng, 0.1, 0.35)
        b.add(lathe([0.0, R, R * 0.12, 0.0], [0.0, 0.0, H, H], body, 28))
        b.add(rounded_box([2.3 * R, 0.01, 2.3 * R], 0.002, body, center=[0, 0.005, 0]))
    else:  # ring
        R = _u(rng, 0.04, 0.1)
        r = R * _u(rng, 0.25, 0.5)
        b.add(torus(R, r, body, 32, 12).transformed(rotation_z(np.pi / 2), [0, r, 0]))


def _clutter_boxy(b: _Builder, rng: np.random.Generator, kind: str) -> None:
    """Boxy or thin clutter: remote, tissue box, blocks, phone, pen."""
    body = b.slot("body")
    if kind == "remote":
        W, L = _u(rng, 0.035, 0.06), _u(rng, 0.12, 0.22)
        b.add(rounded_box([W, 0.018, L], 0.006, body, center=[0, 0.009, 0]))
        keys = b.slot("tyre")
        for j in range(int(rng.integers(3, 7))):
            b.add(rounded_box([W * 0.6, 0.003, 0.012], 0.001, keys, center=[0, 0.019, L * (0.3 - 0.09 * j)]))
    elif kind == "tissue_box":
        W, H, D = _u(rng, 0.11, 0.25), _u(rng, 0.07, 0.13), _u(rng, 0.11, 0.13)
        b.add(rounded_box([W, H, D], 0.003, b.slot("print_side"), center=[0, H / 2, 0]))
        b.add(sphere(0.03, b.slot("pages"), 12, 6, squash=0.8).scaled([1.5, 1.0, 0.8]).translated([0, H - 0.01, 0]))
    elif kind == "blocks":
        y = 0.0
        for _ in range(int(rng.integers(2, 5))):
            s = _u(rng, 0.03, 0.07)
            b.add(rounded_box([s, s, s], 0.002, b.slot(str(rng.choice(["body", "print_side", "wood"]))),
                              center=[rng.uniform(-0.01, 0.01), y + s / 2, rng.uniform(-0.01, 0.01)]))
            y += s
    elif kind == "phone":
        W, L = _u(rng, 0.065, 0.08), _u(rng, 0.13, 0.165)
        b.add(rounded_box([W, 0.008, L], 0.003, body, center=[0, 0.004, 0]))
        b.add(rounded_box([W * 0.92, 0.0006, L * 0.9], 0.0002, b.slot("screen"), center=[0, 0.0083, 0]))
    else:  # pen
        L = _u(rng, 0.12, 0.17)
        b.add(segment([0, 0.005, -L / 2], [0, 0.005, L / 2], 0.005, body, 8))


def make_clutter(seed: int, kind: str | None = None) -> ObjectModel:
    """A clutter object (category ``"clutter"``) of real size, drawn from ``seed``."""
    rng = np.random.default_rng([int(seed), 0xC1A77E])
    kind = kind or str(rng.choice(CLUTTER_KINDS))
    if kind not in CLUTTER_KINDS:
        raise ValueError(f"clutter kind: expected one of {', '.join(CLUTTER_KINDS)}, got {kind!r}")
    b = _Builder()
    if kind in ("plate", "fruit", "ball", "lamp", "plant", "cone", "ring"):
        _clutter_round(b, rng, kind)
    else:
        _clutter_boxy(b, rng, kind)
    return b.build("clutter", kind, int(seed))

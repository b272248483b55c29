"""Materials and textures: procedural patterns and the photographs that ship offline.

Textures are (T, T, 3) uint8 RGB squares (``TEXTURE_SIZE``), so that a scene's textures fit one
OpenGL texture array. Photographs come from scikit-image's bundled data (loaded once per
process and cached); the greyscale ones (brick, grass, gravel, ...) are colourised.
"""

from __future__ import annotations

import functools
import logging
from dataclasses import dataclass

import cv2
import numpy as np

log = logging.getLogger(__name__)

TEXTURE_SIZE = 256

_RGB_PHOTOS = ("astronaut", "chelsea", "coffee", "rocket", "hubble_deep_field", "immunohistochemistry",
               "retina", "cat", "colorwheel")
_GREY_PHOTOS = ("brick", "grass", "gravel", "camera", "moon", "coins", "text", "page", "clock")


@dataclass(frozen=True, eq=False)
class Material:
    """A Blinn-Phong material.

    Attributes:
        color: (3,) linear-ish RGB base colour in [0, 1].
        texture: (T, T, 3) uint8 texture or None.
        tex_mix: how strongly the texture replaces the base colour (0 = colour only).
        tex_scale: UV tiling factor.
        specular: specular strength in [0, 1] (Blinn-Phong; with GGX it raises the Fresnel
            reflectance at normal incidence, F0 = 0.02 + 0.06 · specular).
        shininess: Blinn-Phong exponent.
        roughness: GGX roughness in [0.04, 1]; negative: derived from the shininess,
            ``sqrt(2 / (shininess + 2))`` (the usual Blinn-Phong ↔ Beckmann correspondence).
        metallic: 0 dielectric, 1 metal (coloured reflections, no diffuse).
    """

    color: np.ndarray
    texture: np.ndarray | None = None
    tex_mix: float = 0.0
    tex_scale: float = 1.0
    specular: float = 0.2
    shininess: float = 16.0
    roughness: float = -1.0
    metallic: float = 0.0

    @property
    def effective_roughness(self) -> float:
        if self.roughness >= 0:
            return float(np.clip(self.roughness, 0.04, 1.0))
        return float(np.clip(np.sqrt(2.0 / (max(self.shininess, 1.0) + 2.0)), 0.04, 1.0))


@functools.lru_cache(maxsize=1)
def photos() -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
    """(RGB photos, greyscale photos) from scikit-image's offline data, each ≤ 512 px a side."""
    import skimage.data as skd

    def load(name: str) -> np.ndarray | None:
        try:
            img = getattr(skd, name)()
        except Exception as exc:  # a data file missing from this install
            log.debug("skimage.data.%s unavailable: %s", name, exc)
            return None
        img = np.asarray(img)
        if img.dtype == bool:
            img = img.astype(np.uint8) * 255
        if img.ndim == 3:
            img = img[..., :3]
        s = 512 / max(img.shape[:2])
        if s < 1:
            img = cv2.resize(img, (int(img.shape[1] * s), int(img.shape[0] * s)), interpolation=cv2.INTER_AREA)
        return np.ascontiguousarray(img)

    rgb = tuple(p for p in (load(n) for n in _RGB_PHOTOS) if p is not None)
    try:
        import skimage.data as skd

        left, right, _ = skd.stereo_motorcycle()
        rgb = rgb + tuple(cv2.resize(x, (512, 345), interpolation=cv2.INTER_AREA) for x in (left, right))
    except Exception as exc:
        log.debug("stereo_motorcycle unavailable: %s", exc)
    rgb = rgb + tuple(_matplotlib_photos())
    grey = tuple(p for p in (load(n) for n in _GREY_PHOTOS) if p is not None)
    if not rgb or not grey:
        raise RuntimeError("scikit-image's bundled photographs are missing (skimage.data)")
    return rgb, grey


#: RGB photographs shipped inside matplotlib's wheel (``mpl-data/sample_data``); read as files,
#: without importing matplotlib.
_MPL_PHOTOS = ("grace_hopper.jpg",)


def _matplotlib_photos() -> list[np.ndarray]:
    import importlib.util
    from pathlib import Path

    spec = importlib.util.find_spec("matplotlib")
    if spec is None or not spec.submodule_search_locations:
        return []
    folder = Path(list(spec.submodule_search_locations)[0]) / "mpl-data" / "sample_data"
    out = []
    for name in _MPL_PHOTOS:
        img = cv2.imread(str(folder / name), cv2.IMREAD_COLOR)
        if img is None:
            log.debug("matplotlib sample photo %s unavailable", name)
            continue
        img = cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
        s = 512 / max(img.shape[:2])
        if s < 1:
            img = cv2.resize(img, (int(img.shape[1] * s), int(img.shape[0] * s)), interpolation=cv2.INTER_AREA)
        out.append(np.ascontiguousarray(img))
    return out


def random_color(rng: np.random.Generator, sat=(0.0, 1.0), val=(0.15, 1.0)) -> np.ndarray:
    """(3,) RGB in [0, 1] from a random hue, saturation and value."""
    h = rng.uniform(0, 1)
    s = rng.uniform(*sat)
    v = rng.uniform(*val)
    i = int(h * 6) % 6
    f = h * 6 - int(h * 6)
    p, q, t = v * (1 - s), v * (1 - f * s), v * (1 - (1 - f) * s)
    return np.array([(v, t, p), (q, v, p), (p, v, t), (p, q, v), (t, p, v), (v, p, q)][i])


def _resize(img: np.ndarray, size: int = TEXTURE_SIZE) -> np.ndarray:
    return cv2.resize(img, (size, size), interpolation=cv2.INTER_AREA if img.shape[0] > size else cv2.INTER_LINEAR)


def photo_crop(rng: np.random.Generator, size: int = TEXTURE_SIZE, grey: bool = False,
               muted: bool = False) -> np.ndarray:
    """A random square crop of an offline photo, colour-jittered (greys are colourised, with
    a low-saturation tint when ``muted``)."""
    rgb, greys = photos()
    pool = greys if grey else rgb
    img = pool[int(rng.integers(len(pool)))]
    h, w = img.shape[:2]
    side = int(rng.uniform(0.3, 1.0) * min(h, w))
    y0, x0 = int(rng.integers(0, h - side + 1)), int(rng.integers(0, w - side + 1))
    crop = _resize(img[y0:y0 + side, x0:x0 + side], size)
    if crop.ndim == 2:
        tint = random_color(rng, (0.05, 0.3) if muted else (0.1, 0.6), (0.6, 1.0))
        crop = (crop[..., None].astype(np.float32) * tint[None, None]).astype(np.uint8)
    else:
        gain = rng.uniform(0.7, 1.3, 3)
        crop = np.clip(crop.astype(np.float32) * gain, 0, 255).astype(np.uint8)
    if rng.random() < 0.5:
        crop = crop[:, ::-1]
    return np.ascontiguousarray(crop)


def value_noise(rng: np.random.Generator, size: int = TEXTURE_SIZE, octaves: int = 4,
                base: int = 4, aniso: float = 1.0) -> np.ndarray:
    """(size, size) float32 fractal value noise in [0, 1] (``aniso`` > 1 stretches along x)."""
    out = np.zeros((size, size), np.float32)
    amp, total = 1.0, 0.0
    for o in range(octaves):
        n = base * 2 ** o
        grid = rng.random((n, max(2, int(n / aniso)))).astype(np.float32)
        out += amp * cv2.resize(grid, (size, size), interpolation=cv2.INTER_CUBIC)
        total += amp
        amp *= 0.5
    out /= total
    lo, hi = out.min(), out.max()
    return (out - lo) / max(hi - lo, 1e-6)


def _two_tone(mask: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Blend colours ``a`` → ``b`` (3,) by ``mask`` (H, W) in [0, 1] → (H, W, 3) uint8."""
    a32 = np.asarray(a, np.float32) * 255
    d32 = np.asarray(b, np.float32) * 255 - a32
    out = mask.astype(np.float32)[..., None] * d32 + a32
    return np.clip(out, 0, 255, out=out).astype(np.uint8)


@functools.lru_cache(maxsize=4)
def _grid(size: int) -> tuple[np.ndarray, np.ndarray]:
    yy, xx = np.mgrid[0:size, 0:size].astype(np.float32) / size
    yy.setflags(write=False)
    xx.setflags(write=False)
    return yy, xx


#: Saturation and value ranges of scenery colours (walls, floors, table tops are mostly muted).
MUTED = ((0.0, 0.35), (0.25, 0.9))


def pattern(rng: np.random.Generator, size: int = TEXTURE_SIZE, muted: bool = False) -> np.ndarray:
    """A random procedural pattern: stripes, checks, dots, noise, wood grain, plaid or gradient
    (``muted``: scenery colours, low saturation and contrast)."""
    kind = str(rng.choice(["stripes", "checker", "dots", "noise", "wood", "plaid", "gradient"]))
    if muted:
        a = random_color(rng, *MUTED)
        b = np.clip(a * rng.uniform(0.6, 0.95) + rng.uniform(-0.05, 0.05, 3), 0, 1)
    else:
        a, b = random_color(rng), random_color(rng)
    yy, xx = _grid(size)
    if kind == "stripes":
        ang = rng.uniform(0, np.pi)
        f = rng.uniform(3, 20)
        m = (np.sin(2 * np.pi * f * (xx * np.cos(ang) + yy * np.sin(ang))) > rng.uniform(-0.5, 0.5)).astype(np.float32)
    elif kind == "checker":
        f = int(rng.integers(2, 12))
        m = ((np.floor(xx * f) + np.floor(yy * f)) % 2).astype(np.float32)
    elif kind == "dots":
        f = rng.uniform(4, 14)
        r = rng.uniform(0.15, 0.4)
        m = ((((xx * f) % 1 - 0.5) ** 2 + ((yy * f) % 1 - 0.5) ** 2) < r * r).astype(np.float32)
    elif kind == "noise":
        m = value_noise(rng, size, 5, int(rng.integers(2, 8)))
    elif kind == "wood":
        n = value_noise(rng, size, 3, 3, aniso=6.0)
        m = (np.sin((yy * rng.uniform(10, 40) + 6 * n) * np.pi) * 0.5 + 0.5) ** 2
        a = np.array([0.45, 0.28, 0.14]) * rng.uniform(0.6, 1.3)
        b = a * rng.uniform(0.5, 0.8)
    elif kind == "plaid":
        f = rng.uniform(3, 10)
        m = 0.5 * ((np.sin(2 * np.pi * f * xx) > 0.3).astype(np.float32) + (np.sin(2 * np.pi * f * yy) > 0.3))
    else:
        m = np.clip(xx * np.cos(rng.uniform(0, 6.3)) + yy * np.sin(rng.uniform(0, 6.3)) + 0.5, 0, 1)
    return _two_tone(m.astype(np.float32), a, b)


def pattern_wood(rng: np.random.Generator, size: int = TEXTURE_SIZE) -> np.ndarray:
    """Wood grain in natural browns."""
    yy, _ = _grid(size)
    n = value_noise(rng, size, 3, 3, aniso=6.0)
    m = (np.sin((yy * rng.uniform(10, 40) + 6 * n) * np.pi) * 0.5 + 0.5) ** 2
    a = np.array([0.45, 0.28, 0.14]) * rng.uniform(0.6, 1.4)
    return _two_tone(m.astype(np.float32), np.clip(a, 0, 1), a * rng.uniform(0.5, 0.8))


def print_texture(rng: np.random.Generator, size: int = TEXTURE_SIZE) -> np.ndarray:
    """A 'printed' packaging/cover design: background, a photo panel, colour blocks, text bars."""
    base = pattern(rng, size) if rng.random() < 0.4 else np.full((size, size, 3), random_color(rng) * 255, np.uint8)
    img = base.copy()
    if rng.random() < 0.8:
        w = int(size * rng.uniform(0.4, 0.9))
        h = int(size * rng.uniform(0.3, 0.7))
        x0, y0 = int(rng.integers(0, size - w + 1)), int(rng.integers(0, size - h + 1))
        img[y0:y0 + h, x0:x0 + w] = cv2.resize(photo_crop(rng, size), (w, h), interpolation=cv2.INTER_AREA)
    for _ in range(int(rng.integers(1, 4))):
        w, h = int(size * rng.uniform(0.2, 1.0)), int(size * rng.uniform(0.05, 0.2))
        x0, y0 = int(rng.integers(0, size - w + 1)), int(rng.integers(0, size - h + 1))
        img[y0:y0 + h, x0:x0 + w] = random_color(rng) * 255
    ink = random_color(rng, val=(0.0, 0.4)) * 255 if rng.random() < 0.7 else np.array([255.0, 255, 255])
    y = int(rng.integers(size // 16, size // 4))
    while y < size - 8:
        hgt = int(rng.integers(3, 12))
        x0 = int(rng.integers(4, size // 3))
        words = rng.integers(2, 8)
        x = x0
        for _ in range(words):
            wl = int(rng.integers(6, 40))
            if x + wl > size - 4:
                break
            img[y:y + hgt, x:x + wl] = ink
            x += wl + int(rng.integers(3, 8))
        y += hgt + int(rng.integers(4, 30))
    return img


def keyboard_texture(rng: np.random.Generator, size: int = TEXTURE_SIZE) -> np.ndarray:
    """Dark key caps on a grid."""
    bg = random_color(rng, (0, 0.2), (0.02, 0.15))
    key = np.clip(bg + rng.uniform(0.05, 0.3), 0, 1) if rng.random() < 0.8 else random_color(rng, (0, 0.1), (0.7, 0.95))
    yy, xx = _grid(size)
    m = ((xx * 15) % 1 < 0.82) & ((yy * 6) % 1 < 0.78)
    return _two_tone(m.astype(np.float32), bg, key)


def page_texture(rng: np.random.Generator, size: int = TEXTURE_SIZE) -> np.ndarray:
    """Fine page lines on off-white (the edge of a page block)."""
    paper = np.array([0.93, 0.9, 0.82]) * rng.uniform(0.85, 1.05)
    yy, xx = _grid(size)
    n = value_noise(rng, size, 2, 4, aniso=8.0)
    m = 0.3 * (np.sin(2 * np.pi * 60 * xx + 3 * n) > 0.6) + 0.1 * n
    return _two_tone(m.astype(np.float32), np.clip(paper, 0, 1), paper * 0.6)


def plain_surface(rng: np.random.Generator, size: int = TEXTURE_SIZE) -> np.ndarray:
    """(size, size, 3) uint8: a plain surface of a real room — one low-saturation colour with a
    faint, low-frequency variation of 3–15 % (laminate, painted wood, linoleum, a tablecloth,
    concrete), not a repeated pattern."""
    a = random_color(rng, *MUTED)
    return _two_tone(value_noise(rng, size, 3, 2), a, np.clip(a * rng.uniform(0.85, 0.97), 0, 1))


def surface_texture(rng: np.random.Generator, size: int = TEXTURE_SIZE, muted: bool = True,
                    plain: float = 0.0) -> np.ndarray:
    """A ground/table surface: colourised photo texture, wood, tiles, carpet noise or a photo
    (``muted``: the colours of real floors and table tops; else any colour); with probability
    ``plain`` a :func:`plain_surface` instead (``plain`` = 0 draws nothing extra from ``rng``,
    so older data sets regenerate byte for byte)."""
    if plain > 0.0 and rng.random() < plain:
        return plain_surface(rng, size)
    kind = rng.random()
    if kind < 0.35:
        return photo_crop(rng, size, grey=True, muted=muted)
    if kind < 0.55:
        return pattern_wood(rng, size) if muted and rng.random() < 0.5 else pattern(rng, size, muted)
    if kind < 0.75:
        n = value_noise(rng, size, 5, 8)
        sv = MUTED if muted else ((0.0, 1.0), (0.2, 0.9))
        a = random_color(rng, *sv)
        b = np.clip(a * rng.uniform(0.5, 0.9), 0, 1) if muted else random_color(rng, *sv)
        return _two_tone(n, a, b)
    return photo_crop(rng, size)


def background_texture(rng: np.random.Generator, size: int = TEXTURE_SIZE, muted: bool = True) -> np.ndarray:
    """A backdrop: a photo crop (60 %) or a procedural image (noise, gradient, pattern);
    ``muted``: plain-wall colours for the procedural ones."""
    if rng.random() < 0.6:
        return photo_crop(rng, size)
    if rng.random() < 0.5:
        n = value_noise(rng, size, 4, 2)
        if muted:
            a = random_color(rng, *MUTED)
            return _two_tone(n, a, np.clip(a * rng.uniform(0.6, 0.95), 0, 1))
        return _two_tone(n, random_color(rng), random_color(rng))
    return pattern(rng, size, muted)


_PLAIN = {
    "metal": dict(sat=(0.0, 0.1), val=(0.35, 0.85), spec=(0.6, 1.0), shin=(30, 120)),
    "tyre": dict(sat=(0.0, 0.15), val=(0.03, 0.15), spec=(0.05, 0.2), shin=(4, 16)),
    "lens_glass": dict(sat=(0.0, 0.4), val=(0.02, 0.1), spec=(0.8, 1.0), shin=(60, 200)),
    "lining": dict(sat=(0.0, 0.3), val=(0.02, 0.2), spec=(0.0, 0.1), shin=(4, 8)),
    "caster": dict(sat=(0.0, 0.1), val=(0.03, 0.2), spec=(0.2, 0.5), shin=(10, 40)),
    "glass": dict(sat=(0.3, 0.9), val=(0.1, 0.5), spec=(0.7, 1.0), shin=(60, 200)),
}


def sample_material(rng: np.random.Generator, role: str) -> Material:
    """Draw a material for a part's ``role`` (see :class:`~catpose.data.synth.shapes.ObjectModel`)."""
    if role in _PLAIN:
        p = _PLAIN[role]
        metal = 1.0 if role == "metal" else 0.0
        return Material(np.minimum(random_color(rng, p["sat"], p["val"]) * (1.0 + 0.4 * metal), 0.95), None, 0.0, 1.0,
                        rng.uniform(*p["spec"]), rng.uniform(*p["shin"]), metallic=metal)
    spec, shin = rng.uniform(0.0, 0.6), rng.uniform(4, 64)
    color = random_color(rng)
    if role in ("label", "cover", "print_front", "print_back", "screen"):
        if role == "screen" and rng.random() < 0.35:
            return Material(random_color(rng, (0, 0.3), (0.01, 0.08)), None, 0.0, 1.0, 0.9, 120)
        return Material(color, print_texture(rng) if role != "screen" else photo_crop(rng), 1.0, 1.0, spec, shin)
    if role in ("print_side", "cover_back"):
        tex = print_texture(rng) if rng.random() < 0.5 else pattern(rng)
        return Material(color, tex, rng.uniform(0.5, 1.0), 1.0, spec, shin)
    if role == "keyboard":
        return Material(color, keyboard_texture(rng), 1.0, 1.0, 0.2, 20)
    if role == "pages":
        return Material(np.array([0.92, 0.9, 0.84]), page_texture(rng), 1.0, 1.0, 0.05, 8)
    if role == "plant":  # leaves and fruit: greens, or a ripe fruit colour
        hue = [np.array([0.25, 0.5, 0.12]), np.array([0.15, 0.35, 0.1]), np.array([0.8, 0.15, 0.1]),
               np.array([0.95, 0.55, 0.1]), np.array([0.9, 0.8, 0.2])][int(rng.integers(5))]
        return Material(np.clip(hue * rng.uniform(0.6, 1.1, 3), 0, 1), None, 0.0, 1.0, rng.uniform(0.1, 0.5),
                        rng.uniform(10, 60))
    if role == "wood":
        return Material(np.ones(3), pattern_wood(rng), 1.0, 1.0, rng.uniform(0.05, 0.3), rng.uniform(8, 30))
    if role == "sole":
        c = [np.array([0.92, 0.92, 0.9]), np.array([0.05, 0.05, 0.05]), np.array([0.55, 0.35, 0.2])][int(rng.integers(3))]
        return Material(c * rng.uniform(0.8, 1.05), None, 0.0, 1.0, 0.1, 10)
    # Generic parts: colour, sometimes a pattern or photo texture.
    r = rng.random()
    if r < 0.45:
        return Material(color, None, 0.0, 1.0, spec, shin)
    if r < 0.8:
        return Material(color, pattern(rng), rng.uniform(0.4, 1.0), float(rng.choice([1.0, 2.0, 4.0])), spec, shin)
    return Material(color, photo_crop(rng, grey=rng.random() < 0.5), rng.uniform(0.3, 1.0), 1.0, spec, shin)


def sample_materials(rng: np.random.Generator, roles: tuple[str, ...]) -> tuple[Material, ...]:
    """One material per role."""
    return tuple(sample_material(rng, r) for r in roles)

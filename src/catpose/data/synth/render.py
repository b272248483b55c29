"""Headless OpenGL rendering with moderngl on EGL (Mesa llvmpipe on the CPU).

One GL context per process (:func:`get_context`), reused for every scene. The renderer takes
OpenCV-convention cameras (``T_cv_from_world``, :class:`~catpose.geometry.camera.Camera`) and
builds the OpenGL matrices itself, so that a world point projects to the same pixel as
``camera.project`` gives (pixel-corner model: pixel ``i`` spans ``[i, i + 1)``).

Each main pass writes two attachments: the RGB image and an object-id image (``0`` scenery,
``k`` ≥ 1 the drawable's id). :meth:`GLRenderer.render_ids` draws chosen drawables alone
(for the visibility computation).
"""

from __future__ import annotations

import logging
import os
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from catpose.data.synth.materials import TEXTURE_SIZE, Material
from catpose.data.synth.primitives import Mesh
from catpose.geometry.camera import Camera

log = logging.getLogger(__name__)

MAX_MATERIALS = 8
MAX_CASTERS = 8
#: Side of the key light's shadow map (texels), rendered once per scene.
SHADOW_MAP_SIZE = 1024
#: Side of the baked (blurred) ground shadow texture, rendered once per scene.
GROUND_SHADOW_SIZE = 512
#: GL eye frame (x right, y up, z backward) from the OpenCV camera frame.
GL_FROM_CV = np.diag([1.0, -1.0, -1.0, 1.0])


class RendererUnavailableError(RuntimeError):
    """No headless OpenGL (EGL) context can be created on this machine."""


_CONTEXT = None
_CONTEXT_PID = -1


def get_context(threads: int | None = None):
    """The process's moderngl EGL context (created on first use).

    Args:
        threads: llvmpipe rasteriser threads (``LP_NUM_THREADS``); only effective before the
            first context of the process is created. Default: leave the environment as it is.

    Raises:
        RendererUnavailableError: EGL is missing or cannot create an OpenGL 3.3 context.
    """
    global _CONTEXT, _CONTEXT_PID
    if _CONTEXT is not None:
        if _CONTEXT_PID == os.getpid():
            return _CONTEXT
        # Mesa's state inherited through fork() is unusable (a new context would hang).
        raise RendererUnavailableError(
            f"this process (pid {os.getpid()}) was forked from pid {_CONTEXT_PID} after that one "
            "created its OpenGL context; render in processes started with 'spawn' or 'forkserver' "
            "(e.g. DataLoader(multiprocessing_context='spawn')), or fork before rendering anything")
    if threads is not None:
        os.environ["LP_NUM_THREADS"] = str(int(threads))
    try:
        import moderngl
    except ImportError as exc:  # pragma: no cover - moderngl is a dependency
        raise RendererUnavailableError(f"moderngl is not installed ({exc}); pip install moderngl") from exc
    try:
        ctx = moderngl.create_standalone_context(backend="egl", require=330)
    except Exception as exc:
        raise RendererUnavailableError(
            "cannot create a headless OpenGL context through EGL "
            f"({type(exc).__name__}: {exc}). The synthetic-data renderer needs libEGL and Mesa "
            "(on Debian/Ubuntu: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri); with no GPU "
            "Mesa's llvmpipe renders on the CPU"
        ) from exc
    log.debug("GL context: %s", ctx.info.get("GL_RENDERER"))
    _CONTEXT, _CONTEXT_PID = ctx, os.getpid()
    return ctx


_VERTEX = """
#version 330
uniform mat4 u_mvp;
uniform mat4 u_model;
in vec3 in_pos;
in vec3 in_normal;
in vec2 in_uv;
in float in_mat;
out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;
flat out int v_mat;
void main() {
    vec4 w = u_model * vec4(in_pos, 1.0);
    v_world = w.xyz;
    v_normal = mat3(u_model) * in_normal;
    v_uv = in_uv;
    v_mat = int(in_mat + 0.5);
    gl_Position = u_mvp * vec4(in_pos, 1.0);
}
"""

_FRAGMENT = """
#version 330
uniform vec3 u_color[8];
uniform float u_spec[8];
uniform float u_shin[8];
uniform float u_rough[8];
uniform float u_metal[8];
uniform float u_texmix[8];
uniform float u_layer[8];
uniform float u_texscale[8];
uniform sampler2DArray u_tex;
uniform sampler2DShadow u_shadow;
uniform sampler2D u_gshadow;  // baked ground plane y = 0: r = soft cast shadow, g = contact shadow
uniform vec4 u_gshadow_xf;    // its region: x0, z0, 1 / width, 1 / depth (world metres)
uniform mat4 u_light_vp;     // world -> light clip space (orthographic), z in [-1, 1]
uniform float u_pcf;         // PCF tap offset in shadow-map uv (soft shadow penumbra)
uniform float u_nbias;       // normal-offset bias (world metres)
uniform vec3 u_light_dir;
uniform vec3 u_light_color;
uniform vec3 u_fill_dir;
uniform vec3 u_fill_color;
uniform vec3 u_ambient;
uniform vec3 u_env_sky;      // environment tint above the horizon (from the backdrop photo)
uniform vec3 u_env_ground;   // ... and below it (from the ground texture)
uniform vec3 u_eye;
const int u_mode = MODE;     // 0 lit, 1 unlit (backdrop), 2 ground (lit + soft shadows)
const int u_pbr = PBR;       // 1: GGX + Schlick Fresnel + environment light; 0: Blinn-Phong
const int u_smap = SMAP;     // 1: shadow map (objects cast on everything); 0: ground footprints
uniform float u_objid;
uniform int u_ncast;
uniform vec4 u_cast[8];      // centre x, centre z, half x, half z (world)
uniform vec4 u_cast2[8];     // cos yaw, sin yaw, height, strength
in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
flat in int v_mat;
layout(location = 0) out vec4 f_color;   // rgb + object id / 255 in alpha

float footprint(vec2 p, int i) {
    vec2 d = p - u_cast[i].xy;
    vec2 q = vec2(u_cast2[i].x * d.x - u_cast2[i].y * d.y, u_cast2[i].y * d.x + u_cast2[i].x * d.y);
    vec2 e = abs(q) - u_cast[i].zw;
    return length(max(e, 0.0)) + min(max(e.x, e.y), 0.0);
}

float shadow_pcf(vec3 p, vec3 n) {
    vec4 c = u_light_vp * vec4(p + n * u_nbias, 1.0);
    vec3 q = c.xyz * 0.5 + 0.5;
    if (q.x <= 0.0 || q.x >= 1.0 || q.y <= 0.0 || q.y >= 1.0 || q.z >= 1.0) return 1.0;
    float z = q.z - 0.002;
    // 4 bilinear (2x2) compare taps, rotated per pixel (interleaved gradient noise): a soft
    // edge without the ghost copies of a fixed pattern.
    float a = 6.2831853 * fract(52.9829189 * fract(dot(gl_FragCoord.xy, vec2(0.06711056, 0.00583715))));
    vec2 d1 = u_pcf * vec2(cos(a), sin(a));
    vec2 d2 = 0.5 * vec2(-d1.y, d1.x);
    float s = texture(u_shadow, vec3(q.xy + d1, z)) + texture(u_shadow, vec3(q.xy - d1, z));
    s += texture(u_shadow, vec3(q.xy + d2, z)) + texture(u_shadow, vec3(q.xy - d2, z));
    return 0.25 * s;
}

void main() {
    int m = clamp(v_mat, 0, 7);
    vec3 base = u_color[m];
    if (u_layer[m] >= 0.0) {
        vec3 t = texture(u_tex, vec3(v_uv * u_texscale[m], u_layer[m])).rgb;
        base = mix(base, t, u_texmix[m]);
    }
    float fid = u_objid / 255.0;
    if (u_mode == 1) {
        f_color = vec4(base * u_ambient.x, fid);
        return;
    }
    vec3 n = normalize(v_normal);
    vec3 V = normalize(u_eye - v_world);
    if (dot(n, V) < 0.0) n = -n;
    vec3 L = normalize(u_light_dir);
    float lit = 1.0;
    float ao = 1.0;
    if (u_smap == 1) {
        if (u_mode == 2) {
            vec2 g = (v_world.xz - u_gshadow_xf.xy) * u_gshadow_xf.zw;
            if (g.x > 0.0 && g.x < 1.0 && g.y > 0.0 && g.y < 1.0) {
                vec2 sh = texture(u_gshadow, g).rg;
                lit = 1.0 - sh.r;
                ao = 1.0 - 0.6 * sh.g;
            }
        } else if (dot(n, L) > 0.0) {  // facing away from the light: unlit anyway
            lit = shadow_pcf(v_world, n);
        }
    }
    if (u_mode == 2 && u_smap == 0) {
        vec2 shift = L.xz / max(L.y, 0.2);
        for (int i = 0; i < u_ncast; ++i) {
            float h = u_cast2[i].z;
            float reach = length(u_cast[i].zw) + h * (length(shift) + 0.25) + 0.05;
            if (length(v_world.xz - u_cast[i].xy) > reach) continue;  // far from this caster
            float occ = 0.0;
            for (int k = 0; k < 3; ++k) {
                float y = h * (0.15 + 0.35 * float(k));
                vec2 p = v_world.xz + shift * y;
                float d = footprint(p, i);
                float soft = 0.01 + 0.08 * y;
                occ = max(occ, 1.0 - smoothstep(-soft, soft, d));
            }
            lit *= 1.0 - u_cast2[i].w * occ;
            // Contact shadow: ambient occlusion darkening the ground around the footprint.
            float d0 = footprint(v_world.xz, i);
            ao *= 1.0 - 0.45 * u_cast2[i].w * (1.0 - smoothstep(0.0, 0.03 + 0.2 * h, d0));
        }
    }
    float ndl = max(dot(n, L), 0.0);
    vec3 fill = u_fill_color * max(dot(n, normalize(u_fill_dir)), 0.0);
    vec3 col;
    if (u_pbr == 1) {
        float r = clamp(u_rough[m], 0.04, 1.0);
        float a2 = r * r * r * r;
        vec3 H = normalize(L + V);
        float ndh = max(dot(n, H), 0.0);
        float ndv = max(dot(n, V), 1e-3);
        float vdh = max(dot(V, H), 0.0);
        float dd = ndh * ndh * (a2 - 1.0) + 1.0;
        float D = a2 / (3.14159265 * dd * dd);
        float k = (r + 1.0) * (r + 1.0) / 8.0;
        float G = ndv / (ndv * (1.0 - k) + k) * ndl / (ndl * (1.0 - k) + k);
        vec3 F0 = mix(vec3(0.02 + 0.06 * u_spec[m]), base, u_metal[m]);
        vec3 F = F0 + (1.0 - F0) * pow(1.0 - vdh, 5.0);
        vec3 spec = D * G * F / (4.0 * ndv * max(ndl, 1e-3) + 1e-4);
        vec3 kd = (1.0 - F) * (1.0 - u_metal[m]);
        vec3 env = mix(u_env_ground, u_env_sky, 0.5 + 0.5 * n.y);
        vec3 R = reflect(-V, n);
        vec3 env_r = mix(u_env_ground, u_env_sky, smoothstep(-0.3, 0.3, R.y));
        vec3 Fv = F0 + (max(vec3(1.0 - r), F0) - F0) * pow(1.0 - ndv, 5.0);
        vec3 amb = u_ambient * env * ao;
        col = kd * base * (amb + fill + u_light_color * ndl * lit)
            + u_light_color * spec * ndl * lit
            + u_ambient * env_r * Fv * (1.0 - 0.7 * r) * ao;
    } else {
        vec3 H = normalize(L + V);
        float sp = u_spec[m] * pow(max(dot(n, H), 0.0), u_shin[m]);
        vec3 amb = u_ambient * (0.8 + 0.2 * n.y) * ao;
        col = base * (amb + fill + u_light_color * ndl * lit) + u_light_color * sp * lit;
    }
    f_color = vec4(col, fid);
}
"""

_ID_VERTEX = """
#version 330
uniform mat4 u_mvp;
in vec3 in_pos;
void main() { gl_Position = u_mvp * vec4(in_pos, 1.0); }
"""

_ID_FRAGMENT = """
#version 330
uniform float u_objid;
layout(location = 0) out float f_id;
void main() { f_id = u_objid / 255.0; }
"""


@dataclass(frozen=True, eq=False)
class Drawable:
    """A mesh placed in the world.

    Attributes:
        mesh: geometry in its own frame.
        materials: one material per slot of ``mesh.material`` (≤ 8).
        T_world_from_obj: (4, 4) rigid placement.
        object_id: id written to the id image (0 = scenery; 1..255).
        mode: ``"lit"``, ``"unlit"`` (backdrop) or ``"ground"`` (receives soft shadows).
    """

    mesh: Mesh
    materials: tuple[Material, ...]
    T_world_from_obj: np.ndarray
    object_id: int = 0
    mode: str = "lit"


@dataclass(frozen=True)
class Lighting:
    """A directional key light (casting the shadows), an optional unshadowed fill light and
    hemispheric ambient; directions point towards the lights (world).

    Attributes:
        pbr: GGX microfacet specular with Schlick Fresnel, per-material roughness / metalness,
            and an environment light (hemispheric ambient and a blurred reflection) tinted by
            the mean colours of the backdrop (above the horizon) and the ground (below);
            ``False``: the older Blinn-Phong model with a neutral ambient.
        env_mix: how strongly the environment colours tint the ambient (0 = neutral, 1 = the
            photos' own hue).
        shadow_map: every object casts a shadow-mapped (PCF-filtered) shadow on every lit
            surface, itself and the other objects included; ``False``: analytic soft footprints
            on the ground only. Contact shadows (ground darkening round each footprint) are
            drawn either way.
        shadow_softness: penumbra half-width of the shadow-map filter, metres.
    """

    direction: np.ndarray
    color: np.ndarray
    ambient: np.ndarray
    backdrop_gain: float = 1.0
    fill_direction: np.ndarray = field(default_factory=lambda: np.array([0.0, 1.0, 0.0]))
    fill_color: np.ndarray = field(default_factory=lambda: np.zeros(3))
    pbr: bool = False
    env_mix: float = 0.0
    shadow_map: bool = False
    shadow_softness: float = 0.01


@dataclass(frozen=True)
class ShadowCaster:
    """A soft rectangular ground shadow: footprint centre (x, z), half-sizes, yaw, height."""

    center_xz: tuple[float, float]
    half_xz: tuple[float, float]
    yaw: float
    height: float
    strength: float = 0.7


def projection_from_intrinsics(camera: Camera, near: float, far: float) -> np.ndarray:
    """(4, 4) OpenGL projection reproducing ``camera.project`` with image row 0 at the top.

    Used with the GL eye frame ``GL_FROM_CV @ T_cv_from_world``; the framebuffer is read back
    bottom-up and flipped.
    """
    W, H = camera.width, camera.height
    P = np.zeros((4, 4))
    P[0, 0] = 2 * camera.fx / W
    P[0, 2] = -(2 * camera.cx / W - 1)
    P[1, 1] = 2 * camera.fy / H
    P[1, 2] = -(1 - 2 * camera.cy / H)
    P[2, 2] = -(far + near) / (far - near)
    P[2, 3] = -2 * far * near / (far - near)
    P[3, 2] = -1.0
    return P


def _environment_tints(drawables: Sequence[Drawable], mix: float) -> tuple[np.ndarray, np.ndarray]:
    """(sky, ground) (3,) tints of the environment light: the mean colour of the unlit
    backdrop's texture and of the ground's, normalised to mean 1 (the lighting's ambient sets
    the intensity; a dim photo still tints, never blacks out) and blended with white by ``mix``;
    the ground bounce is 0.75x as bright."""
    def mean_color(mode: str) -> np.ndarray:
        cols = []
        for d in drawables:
            if d.mode != mode:
                continue
            for mt in d.materials:
                c = np.asarray(mt.color, float)
                if mt.texture is not None:
                    t = mt.texture.reshape(-1, 3)[::7].mean(0) / 255.0
                    c = (1 - mt.tex_mix) * c + mt.tex_mix * t
                cols.append(c)
        if not cols:
            return np.ones(3)
        c = np.mean(cols, axis=0)
        return np.clip(c / max(float(c.mean()), 0.08), 0.0, 2.0)

    sky = (1 - mix) + mix * mean_color("unlit")
    ground = 0.75 * ((1 - mix) + mix * mean_color("ground"))
    if mix == 0.0:
        ground = np.ones(3)
    return sky, ground


def _blur_large(img: np.ndarray, sigma: float) -> np.ndarray:
    """Gaussian blur of a (n, n) uint8 image by ``sigma`` pixels; a wide blur runs on a
    downsampled copy (by up to 8x, keeping σ ≥ 1.5 px there) and is upsampled back (bilinear)."""
    import cv2

    sigma = max(float(sigma), 0.6)
    f = int(2 ** int(np.clip(np.floor(np.log2(sigma / 1.5)), 0, 3)))
    if f == 1:
        return cv2.GaussianBlur(img, (0, 0), sigma)
    n = img.shape[0]
    small = cv2.resize(img, (n // f, n // f), interpolation=cv2.INTER_AREA)
    small = cv2.GaussianBlur(small, (0, 0), sigma / f)
    return cv2.resize(small, (n, n), interpolation=cv2.INTER_LINEAR)


def _set(prog, name: str, value) -> None:
    """Set a uniform if the program uses it (the compiler drops unused ones)."""
    u = prog.get(name, None)
    if u is not None:
        u.value = value


def _write(prog, name: str, data: bytes) -> None:
    u = prog.get(name, None)
    if u is not None:
        n = getattr(u, "array_length", 1)
        full = 4 * u.dimension * n
        u.write(data[:full] if len(data) > full else data)


def _vertex_array(ctx, prog, vbo, ibo):
    """A VAO over the interleaved (pos 3, normal 3, uv 2, material 1) floats, binding only the
    attributes ``prog`` uses."""
    fmt, names = [], []
    for name, n in (("in_pos", 3), ("in_normal", 3), ("in_uv", 2), ("in_mat", 1)):
        if prog.get(name, None) is not None:
            fmt.append(f"{n}f")
            names.append(name)
        else:
            fmt.append(f"{4 * n}x")
    return ctx.vertex_array(prog, [(vbo, " ".join(fmt), *names)], index_buffer=ibo, index_element_size=4)


def _f4(m: np.ndarray) -> bytes:
    return np.ascontiguousarray(np.asarray(m, dtype=np.float64).T, dtype=np.float32).tobytes()


class GLRenderer:
    """Renders scenes of :class:`Drawable` into RGB + object-id images.

    Example:
        >>> r = GLRenderer()                                     # doctest: +SKIP
        >>> r.load_scene(drawables, lighting, casters)           # doctest: +SKIP
        >>> rgb, ids = r.render(camera, T_cv_from_world)         # doctest: +SKIP
    """

    def __init__(self, threads: int | None = None) -> None:
        self.ctx = get_context(threads)
        self.pid = os.getpid()
        # One program per (mode, shading model, shadow technique), compiled on first use, so that
        # llvmpipe compiles each code path alone.
        self._progs: dict[tuple[int, int, int], object] = {}
        self._smap_tex = None
        self._smap_fbo = None
        self._gs_fbo = None
        self._gs_tex = None
        self._gs_xf = (0.0, 0.0, 0.0, 0.0)
        self._light_vp = np.eye(4)
        self._env = (np.ones(3), np.ones(3))
        self.id_prog = self.ctx.program(vertex_shader=_ID_VERTEX, fragment_shader=_ID_FRAGMENT)
        self._fbos: dict = {}
        self._scene: list = []
        self._tex = None
        self._lighting: Lighting | None = None
        self._casters: tuple[ShadowCaster, ...] = ()

    # ------------------------------------------------------------ resources
    def _program(self, mode: int, pbr: bool, smap: bool):
        key = (mode, int(pbr), int(smap))
        if key not in self._progs:
            frag = _FRAGMENT.replace("MODE", str(mode)).replace("PBR", str(key[1])).replace("SMAP", str(key[2]))
            self._progs[key] = self.ctx.program(vertex_shader=_VERTEX, fragment_shader=frag)
        return self._progs[key]

    def _shadow_target(self):
        if self._smap_tex is None:
            import moderngl

            self._smap_tex = self.ctx.depth_texture((SHADOW_MAP_SIZE, SHADOW_MAP_SIZE))
            self._smap_tex.compare_func = "<="
            self._smap_tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
            self._smap_tex.repeat_x = self._smap_tex.repeat_y = False
            self._smap_fbo = self.ctx.framebuffer(depth_attachment=self._smap_tex)
        return self._smap_fbo

    def _render_shadow_map(self, lighting: Lighting) -> None:
        """Depth of every object (id ≥ 1) seen from the key light (orthographic), once per scene:
        the scene is static, so the map serves every frame of the video."""
        import moderngl

        objs = [it for it in self._scene if it["id"] > 0]
        pts = []
        for it in objs:
            lo, hi = it["bounds"]
            corners = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
            pts.append((corners @ it["T"].T)[:, :3])
        if not pts:
            self._light_vp = np.eye(4)
            self._gs_xf = (0.0, 0.0, 0.0, 0.0)
            return
        P = np.concatenate(pts)
        center = (P.min(0) + P.max(0)) / 2
        radius = float(np.linalg.norm(P - center, axis=1).max()) * 1.05 + 0.05
        Ld = np.asarray(lighting.direction, float)
        Ld = Ld / np.linalg.norm(Ld)
        eye = center + Ld * (radius + 0.5)
        fwd = -Ld
        up = np.array([0.0, 0.0, 1.0]) if abs(fwd[1]) > 0.99 else np.array([0.0, 1.0, 0.0])
        right = np.cross(fwd, up)
        right /= np.linalg.norm(right)
        up = np.cross(right, fwd)
        view = np.eye(4)
        view[0, :3], view[1, :3], view[2, :3] = right, up, -fwd
        view[:3, 3] = -view[:3, :3] @ eye
        near, far = 0.01, 2 * radius + 1.0
        proj = np.diag([1 / radius, 1 / radius, -2 / (far - near), 1.0])
        proj[2, 3] = -(far + near) / (far - near)
        self._light_vp = proj @ view
        fbo = self._shadow_target()
        fbo.use()
        self.ctx.enable(moderngl.DEPTH_TEST)
        fbo.clear(depth=1.0)
        for it in objs:
            self.id_prog["u_mvp"].write(_f4(self._light_vp @ it["T"]))
            self.id_prog["u_objid"].value = float(it["id"])
            it["id_vao"].render(moderngl.TRIANGLES)
        self._pcf = float(lighting.shadow_softness / radius / 2)
        self._nbias = float(2.5 * 2 * radius / SHADOW_MAP_SIZE)
        self._bake_ground_shadow(objs, P, Ld, lighting.shadow_softness)

    def _bake_ground_shadow(self, objs: list, P: np.ndarray, Ld: np.ndarray, softness: float) -> None:
        """The objects' shadows on the ground plane y = 0 as one texture, once per scene, so that
        the ground pays one texture look-up per pixel:

        - r: the cast shadow, the meshes projected onto the plane along the light and blurred
          by the penumbra (Gaussian, σ = ``softness``);
        - g: the contact shadow, the meshes projected straight down (their footprint from
          above) and blurred by 1.5 cm + 8 % of the mean object height (ambient occlusion
          of the ground near and under each object).
        """
        import moderngl

        ly = max(float(Ld[1]), 0.2)
        shear = np.array([Ld[0] / ly, Ld[2] / ly])
        ground = P[:, [0, 2]] - P[:, 1:2] * shear[None]
        pts = np.concatenate([P[:, [0, 2]], ground])
        heights = np.array([float((it["T"][:3, :3] @ (it["bounds"][1] - it["bounds"][0]))[1]) for it in objs])
        contact = 0.015 + 0.08 * float(np.mean(np.abs(heights)))
        pad = 3 * max(softness, contact) + 0.02
        lo, hi = pts.min(0) - pad, pts.max(0) + pad
        ext = hi - lo
        n = GROUND_SHADOW_SIZE
        if self._gs_fbo is None:
            self._gs_fbo = self.ctx.framebuffer(color_attachments=[self.ctx.renderbuffer((n, n), 1)])
        self._gs_fbo.use()
        self.ctx.disable(moderngl.DEPTH_TEST)
        maps = []
        for sh, strength in ((shear, False), (np.zeros(2), True)):
            # clip = ((x − sx·y) − lo) / ext · 2 − 1 (x → u, z → v); depth unused.
            M = np.zeros((4, 4))
            M[0, 0], M[0, 1], M[0, 3] = 2 / ext[0], -2 * sh[0] / ext[0], -2 * lo[0] / ext[0] - 1
            M[1, 2], M[1, 1], M[1, 3] = 2 / ext[1], -2 * sh[1] / ext[1], -2 * lo[1] / ext[1] - 1
            M[3, 3] = 1.0
            self._gs_fbo.clear(0.0, 0.0, 0.0, 0.0)
            for it in objs:
                self.id_prog["u_mvp"].write(_f4(M @ it["T"]))
                self.id_prog["u_objid"].value = 255.0 * (it["shadow"] if strength else 1.0)
                it["id_vao"].render(moderngl.TRIANGLES)
            maps.append(np.frombuffer(self._gs_fbo.read(components=1), np.uint8).reshape(n, n))
        px = n / float(ext.max())
        cast = _blur_large(maps[0], softness * px)
        touch = _blur_large(maps[1], contact * px)
        if self._gs_tex is None:
            self._gs_tex = self.ctx.texture((n, n), 2)
            self._gs_tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
            self._gs_tex.repeat_x = self._gs_tex.repeat_y = False
        self._gs_tex.write(np.ascontiguousarray(np.stack([cast, touch], -1)).tobytes())
        self._gs_xf = (float(lo[0]), float(lo[1]), float(1 / ext[0]), float(1 / ext[1]))

    def _fbo(self, size: tuple[int, int], with_color: bool):
        key = (size, with_color)
        if key not in self._fbos:
            attachments = [self.ctx.renderbuffer(size, 4 if with_color else 1)]
            self._fbos[key] = self.ctx.framebuffer(color_attachments=attachments,
                                                   depth_attachment=self.ctx.depth_renderbuffer(size))
        return self._fbos[key]

    def release_scene(self) -> None:
        for item in self._scene:
            for obj in (item["vao"], item["id_vao"], item["vbo"], item["ibo"]):
                obj.release()
        self._scene = []
        if self._tex is not None:
            self._tex.release()
            self._tex = None

    def load_scene(self, drawables: Sequence[Drawable], lighting: Lighting,
                   casters: Sequence[ShadowCaster] = ()) -> None:
        """Upload the scene's meshes and textures (replaces the previous scene)."""
        self.release_scene()
        layers: dict[int, int] = {}
        images: list[np.ndarray] = []
        for d in drawables:
            if len(d.materials) > MAX_MATERIALS:
                raise ValueError(f"Drawable: at most {MAX_MATERIALS} materials, got {len(d.materials)}")
            for mat in d.materials:
                if mat.texture is not None and id(mat.texture) not in layers:
                    if mat.texture.shape != (TEXTURE_SIZE, TEXTURE_SIZE, 3):
                        raise ValueError(f"texture: expected ({TEXTURE_SIZE}, {TEXTURE_SIZE}, 3), got {mat.texture.shape}")
                    layers[id(mat.texture)] = len(images)
                    images.append(mat.texture)
        if not images:
            images.append(np.full((TEXTURE_SIZE, TEXTURE_SIZE, 3), 255, np.uint8))
        data = np.ascontiguousarray(np.stack(images)[:, ::-1])  # row 0 = v 0 (bottom)
        self._tex = self.ctx.texture_array((TEXTURE_SIZE, TEXTURE_SIZE, len(images)), 3, data.tobytes())
        self._tex.build_mipmaps()
        import moderngl

        self._tex.filter = (moderngl.LINEAR_MIPMAP_NEAREST, moderngl.LINEAR)
        self._tex.anisotropy = 1.0
        self._tex.repeat_x = self._tex.repeat_y = True
        for d in drawables:
            m = d.mesh
            verts = np.concatenate([m.positions, m.normals, m.uvs, m.material[:, None].astype(np.float32)], axis=1)
            vbo = self.ctx.buffer(np.ascontiguousarray(verts, dtype=np.float32).tobytes())
            ibo = self.ctx.buffer(np.ascontiguousarray(m.faces, dtype=np.int32).tobytes())
            mode = {"lit": 0, "unlit": 1, "ground": 2}[d.mode]
            prog = self._program(mode, lighting.pbr, lighting.shadow_map and mode != 1)
            vao = _vertex_array(self.ctx, prog, vbo, ibo)
            id_vao = self.ctx.vertex_array(self.id_prog, [(vbo, "3f 24x", "in_pos")], index_buffer=ibo,
                                           index_element_size=4)
            mats = list(d.materials) + [Material(np.ones(3))] * (MAX_MATERIALS - len(d.materials))
            uniforms = {
                "u_color": np.array([mt.color for mt in mats], np.float32).tobytes(),
                "u_spec": np.array([mt.specular for mt in mats], np.float32).tobytes(),
                "u_shin": np.array([max(mt.shininess, 1.0) for mt in mats], np.float32).tobytes(),
                "u_rough": np.array([mt.effective_roughness for mt in mats], np.float32).tobytes(),
                "u_metal": np.array([mt.metallic for mt in mats], np.float32).tobytes(),
                "u_texmix": np.array([mt.tex_mix for mt in mats], np.float32).tobytes(),
                "u_layer": np.array([layers[id(mt.texture)] if mt.texture is not None else -1.0 for mt in mats],
                                    np.float32).tobytes(),
                "u_texscale": np.array([mt.tex_scale for mt in mats], np.float32).tobytes(),
            }
            self._scene.append(dict(vao=vao, id_vao=id_vao, vbo=vbo, ibo=ibo, uniforms=uniforms, mode=mode, prog=prog,
                                    bounds=(m.positions.min(0), m.positions.max(0)),
                                    T=np.asarray(d.T_world_from_obj, np.float64), id=int(d.object_id)))
        self._lighting = lighting
        self._casters = tuple(casters)[:MAX_CASTERS]
        objects = [it for it in self._scene if it["id"] > 0]
        for k, it in enumerate(objects):  # casters are given in the objects' order
            it["shadow"] = float(casters[k].strength) if len(casters) == len(objects) else 0.7
        self._env = _environment_tints(drawables, lighting.env_mix if lighting.pbr else 0.0)
        if lighting.shadow_map:
            self._render_shadow_map(lighting)

    # ------------------------------------------------------------ drawing
    def _set_frame_uniforms(self, T_cv_from_world: np.ndarray) -> None:
        lt = self._lighting
        eye = -T_cv_from_world[:3, :3].T @ T_cv_from_world[:3, 3]
        cast = np.zeros((MAX_CASTERS, 4), np.float32)
        cast2 = np.zeros((MAX_CASTERS, 4), np.float32)
        for i, c in enumerate(self._casters):
            cast[i] = [c.center_xz[0], c.center_xz[1], c.half_xz[0], c.half_xz[1]]
            cast2[i] = [np.cos(c.yaw), np.sin(c.yaw), c.height, c.strength]
        values = {
            "u_light_dir": tuple(np.asarray(lt.direction, float)),
            "u_light_color": tuple(np.asarray(lt.color, float)),
            "u_fill_dir": tuple(np.asarray(lt.fill_direction, float)),
            "u_fill_color": tuple(np.asarray(lt.fill_color, float)),
            "u_eye": tuple(eye),
            "u_tex": 0,
            "u_shadow": 1,
            "u_gshadow": 2,
            "u_gshadow_xf": self._gs_xf,
            "u_ncast": len(self._casters),
            "u_env_sky": tuple(self._env[0]),
            "u_env_ground": tuple(self._env[1]),
        }
        if lt.shadow_map:
            values.update(u_pcf=getattr(self, "_pcf", 0.0), u_nbias=getattr(self, "_nbias", 0.0))
        used = {id(it["prog"]) for it in self._scene}
        for (mode, _, _), p in self._progs.items():
            if id(p) not in used:
                continue
            for name, v in values.items():
                _set(p, name, v)
            _set(p, "u_ambient", (lt.backdrop_gain,) * 3 if mode == 1 else tuple(np.asarray(lt.ambient, float)))
            _write(p, "u_cast", cast.tobytes())
            _write(p, "u_cast2", cast2.tobytes())
            _write(p, "u_light_vp", _f4(self._light_vp))

    def render(self, camera: Camera, T_cv_from_world: np.ndarray, near: float = 0.02,
               far: float = 60.0) -> tuple[np.ndarray, np.ndarray]:
        """Render the loaded scene.

        Args:
            camera: intrinsics and image size.
            T_cv_from_world: (4, 4) world → OpenCV camera frame.

        Returns:
            rgb: (H, W, 3) uint8, row 0 at the top; ids: (H, W) uint8 object ids.
        """
        import moderngl

        size = (camera.width, camera.height)
        fbo = self._fbo(size, True)
        fbo.use()
        self.ctx.enable(moderngl.DEPTH_TEST)
        self.ctx.disable(moderngl.CULL_FACE)
        fbo.clear(0.0, 0.0, 0.0, 1.0, depth=1.0)
        VP = projection_from_intrinsics(camera, near, far) @ GL_FROM_CV @ T_cv_from_world
        self._set_frame_uniforms(T_cv_from_world)
        self._tex.use(0)
        if self._lighting.shadow_map and self._smap_tex is not None:
            self._smap_tex.use(1)
            self._gs_tex.use(2)
        for item in self._scene:
            p = item["prog"]
            for k, v in item["uniforms"].items():
                _write(p, k, v)
            _write(p, "u_mvp", _f4(VP @ item["T"]))
            _write(p, "u_model", _f4(item["T"]))
            _set(p, "u_objid", float(item["id"]))
            item["vao"].render(moderngl.TRIANGLES)
        rgba = np.frombuffer(fbo.read(components=4), np.uint8).reshape(size[1], size[0], 4)[::-1]
        return np.ascontiguousarray(rgba[..., :3]), np.ascontiguousarray(rgba[..., 3])

    def render_ids(self, camera: Camera, T_cv_from_world: np.ndarray, object_ids: Sequence[int],
                   near: float = 0.02, far: float = 60.0) -> np.ndarray:
        """(H, W) uint8 id image of only the drawables whose id is in ``object_ids``."""
        import moderngl

        size = (camera.width, camera.height)
        fbo = self._fbo(size, False)
        fbo.use()
        self.ctx.enable(moderngl.DEPTH_TEST)
        fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        VP = projection_from_intrinsics(camera, near, far) @ GL_FROM_CV @ T_cv_from_world
        wanted = set(int(i) for i in object_ids)
        for item in self._scene:
            if item["id"] in wanted:
                self.id_prog["u_mvp"].write(_f4(VP @ item["T"]))
                self.id_prog["u_objid"].value = float(item["id"])
                item["id_vao"].render(moderngl.TRIANGLES)
        ids = np.frombuffer(fbo.read(components=1, attachment=0), np.uint8).reshape(size[1], size[0])[::-1]
        return np.ascontiguousarray(ids)


_RENDERER: GLRenderer | None = None


def get_renderer(threads: int | None = None) -> GLRenderer:
    """The process-wide :class:`GLRenderer` (one GL context per process)."""
    global _RENDERER
    if _RENDERER is None or _RENDERER.pid != os.getpid():
        _RENDERER = GLRenderer(threads)  # raises in a child forked after GL initialisation
    return _RENDERER

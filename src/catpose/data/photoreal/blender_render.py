"""Render one photoreal scene with Blender's Cycles path tracer (CPU) — the Blender side.

Runs under the ``bpy`` virtual environment (``make photoreal-env``), **not** catpose's: it
imports only ``bpy``, ``json``, ``math`` and the standard library, never catpose (bpy 5.0
requires numpy < 2; catpose uses numpy 2). catpose writes the scene description
(:func:`catpose.data.photoreal.scene.write_scene_json`) and calls::

    .venv-bpy/bin/python blender_render.py SCENE.json OUT_DIR

which writes ``OUT_DIR/frame_NNNN.png`` (8-bit sRGB, one per camera) and
``OUT_DIR/render_log.json`` (seconds per frame, Blender version). Frames already written are
skipped (each PNG is written to ``.tmp.png`` and renamed).

Scene description (JSON; every length in metres; the **Blender world frame**: +z up, the ground
plane / table top at z = 0)::

    {"version": 1, "width": W, "height": H, "samples": 16, "seed": 7, "threads": 0,
     "denoise": true, "max_bounces": 6,
     "intrinsics": {"fx": .., "fy": .., "cx": .., "cy": ..},      # pixels, OpenCV convention
     "cameras": [[16 floats], ...],   # row-major 4x4 T_world_from_cam, Blender's camera frame:
                                      # +x right, +y up, looking down -z
     "objects": [{"mesh": "x.ply", "matrix_world": [16 floats],
                  "bounds": [[xmin, ymin, zmin], [xmax, ymax, zmax]],   # mesh-file frame, check
                  "material": MATERIAL}, ...],
     "ground": {"size": [sx, sy], "thickness": t, "material": MATERIAL, "legs": [...] | null,
                "floor": {"z": -h, "material": MATERIAL} | null},
     "world": {"hdri": "/path/to/x.exr", "strength": 1.0, "rotation": radians,
               "background_strength": 1.0},
     "lights": [{"type": "AREA", "location": [x, y, z], "size": s, "energy": watts,
                 "color": [r, g, b]}]}

    MATERIAL = {"pattern": "plain" | "noise" | "voronoi" | "wave" | "brick" | "magic",
                "color_a": [r, g, b], "color_b": [r, g, b],  # linear RGB in [0, 1]
                "scale": pattern frequency per metre, "detail": 0..15, "distortion": float,
                "roughness": 0..1, "metallic": 0..1, "specular": 0..1 (IOR level),
                "transmission": 0..1, "ior": float, "coat": 0..1, "bump": 0..1}

Camera intrinsics map to Blender's camera exactly: sensor fit horizontal, ``lens = fx ·
sensor_width / W``, ``shift_x = (W/2 − cx) / W``, ``shift_y = (cy − H/2) / W`` (Blender's shift
unit is the fitted sensor side, here the width), square pixels (fx = fy required).
"""

from __future__ import annotations

import json
import os
import sys
import time

PATTERNS = ("plain", "noise", "voronoi", "wave", "brick", "magic")


class SceneError(ValueError):
    """A bad scene description (the message names the field)."""


def _need(d: dict, key: str, where: str):
    if key not in d:
        raise SceneError(f"{where}: missing field {key!r}")
    return d[key]


def _matrix(values, where: str):
    import mathutils

    if not isinstance(values, list) or len(values) != 16:
        raise SceneError(f"{where}: expected 16 numbers (row-major 4x4), got {values!r:.80}")
    return mathutils.Matrix([values[0:4], values[4:8], values[8:12], values[12:16]])


def _reset_scene():
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    return bpy.context.scene


def _material(spec: dict, name: str, where: str):
    """A Principled BSDF material driven by one procedural texture (object coordinates)."""
    import bpy

    pattern = spec.get("pattern", "plain")
    if pattern not in PATTERNS:
        raise SceneError(f"{where}.pattern: expected one of {', '.join(PATTERNS)}, got {pattern!r}")
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nt = mat.node_tree
    bsdf = nt.nodes["Principled BSDF"]
    ca = list(_need(spec, "color_a", where)) + [1.0]
    cb = list(spec.get("color_b", ca[:3])) + [1.0]
    bsdf.inputs["Base Color"].default_value = ca
    bsdf.inputs["Roughness"].default_value = float(spec.get("roughness", 0.5))
    bsdf.inputs["Metallic"].default_value = float(spec.get("metallic", 0.0))
    bsdf.inputs["Specular IOR Level"].default_value = float(spec.get("specular", 0.5))
    bsdf.inputs["IOR"].default_value = float(spec.get("ior", 1.45))
    bsdf.inputs["Transmission Weight"].default_value = float(spec.get("transmission", 0.0))
    bsdf.inputs["Coat Weight"].default_value = float(spec.get("coat", 0.0))
    if pattern == "plain":
        return mat
    coord = nt.nodes.new("ShaderNodeTexCoord")
    mapping = nt.nodes.new("ShaderNodeMapping")
    nt.links.new(coord.outputs["Object"], mapping.inputs["Vector"])
    scale = float(spec.get("scale", 10.0))
    mapping.inputs["Scale"].default_value = (scale, scale, scale)
    if pattern == "noise":
        tex = nt.nodes.new("ShaderNodeTexNoise")
        tex.inputs["Detail"].default_value = float(spec.get("detail", 4.0))
        tex.inputs["Distortion"].default_value = float(spec.get("distortion", 0.0))
        fac = tex.outputs["Fac"]
    elif pattern == "voronoi":
        tex = nt.nodes.new("ShaderNodeTexVoronoi")
        fac = tex.outputs["Distance"]
    elif pattern == "wave":
        tex = nt.nodes.new("ShaderNodeTexWave")
        tex.inputs["Distortion"].default_value = float(spec.get("distortion", 4.0))
        tex.inputs["Detail"].default_value = float(spec.get("detail", 2.0))
        fac = tex.outputs["Fac"]
    elif pattern == "magic":
        tex = nt.nodes.new("ShaderNodeTexMagic")
        tex.inputs["Distortion"].default_value = float(spec.get("distortion", 1.0))
        fac = tex.outputs["Fac"]
    else:  # brick
        tex = nt.nodes.new("ShaderNodeTexBrick")
        tex.inputs["Color1"].default_value = ca
        tex.inputs["Color2"].default_value = cb
        tex.inputs["Mortar"].default_value = list(spec.get("mortar", [0.6, 0.6, 0.58])) + [1.0]
        fac = tex.outputs["Fac"]
    nt.links.new(mapping.outputs["Vector"], tex.inputs["Vector"])
    if pattern == "brick":
        nt.links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
    else:
        ramp = nt.nodes.new("ShaderNodeValToRGB")
        ramp.color_ramp.elements[0].color = ca
        ramp.color_ramp.elements[1].color = cb
        nt.links.new(fac, ramp.inputs["Fac"])
        nt.links.new(ramp.outputs["Color"], bsdf.inputs["Base Color"])
    bump = float(spec.get("bump", 0.0))
    if bump > 0:
        bnode = nt.nodes.new("ShaderNodeBump")
        bnode.inputs["Strength"].default_value = bump
        bnode.inputs["Distance"].default_value = 0.002
        nt.links.new(fac, bnode.inputs["Height"])
        nt.links.new(bnode.outputs["Normal"], bsdf.inputs["Normal"])
    return mat


def _import_ply(path: str, where: str):
    import bpy

    if not os.path.isfile(path):
        raise SceneError(f"{where}.mesh: file not found: {path}")
    before = set(bpy.data.objects)
    bpy.ops.wm.ply_import(filepath=path, forward_axis="Y", up_axis="Z")
    new = [o for o in bpy.data.objects if o not in before]
    if len(new) != 1:
        raise SceneError(f"{where}.mesh: expected one mesh in {path}, got {len(new)}")
    return new[0]


def _check_bounds(obj, bounds, where: str, tol: float = 1e-4) -> None:
    """The imported vertices must span the bounds catpose wrote (guards the axis convention)."""
    if bounds is None:
        return
    vs = [v.co for v in obj.data.vertices]
    lo = [min(v[i] for v in vs) for i in range(3)]
    hi = [max(v[i] for v in vs) for i in range(3)]
    err = max(abs(a - b) for a, b in zip(lo + hi, list(bounds[0]) + list(bounds[1]), strict=True))
    if err > tol:
        raise SceneError(f"{where}.bounds: imported mesh spans {lo}..{hi}, the scene says "
                         f"{bounds[0]}..{bounds[1]} (axis convention mismatch, error {err:.2e} m)")


def _box(name: str, size, center, material):
    import bmesh
    import bpy

    me = bpy.data.meshes.new(name)
    bm = bmesh.new()
    bmesh.ops.create_cube(bm, size=1.0)
    for v in bm.verts:
        v.co.x = v.co.x * size[0] + center[0]
        v.co.y = v.co.y * size[1] + center[1]
        v.co.z = v.co.z * size[2] + center[2]
    bm.to_mesh(me)
    bm.free()
    ob = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(ob)
    ob.data.materials.append(material)
    return ob


def _cylinder(name: str, radius: float, z0: float, z1: float, xy, material):
    import bmesh
    import bpy

    me = bpy.data.meshes.new(name)
    bm = bmesh.new()
    bmesh.ops.create_cone(bm, cap_ends=True, segments=16, radius1=radius, radius2=radius, depth=z1 - z0)
    for v in bm.verts:
        v.co.x += xy[0]
        v.co.y += xy[1]
        v.co.z += (z0 + z1) / 2
    bm.to_mesh(me)
    bm.free()
    ob = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(ob)
    ob.data.materials.append(material)
    for p in me.polygons:
        p.use_smooth = True
    return ob


def _world(spec: dict) -> None:
    import bpy

    hdri = _need(spec, "hdri", "world")
    if not os.path.isfile(hdri):
        raise SceneError(f"world.hdri: file not found: {hdri}")
    world = bpy.data.worlds.new("world")
    bpy.context.scene.world = world
    world.use_nodes = True
    nt = world.node_tree
    bg = nt.nodes["Background"]
    coord = nt.nodes.new("ShaderNodeTexCoord")
    mapping = nt.nodes.new("ShaderNodeMapping")
    env = nt.nodes.new("ShaderNodeTexEnvironment")
    env.image = bpy.data.images.load(hdri, check_existing=True)
    mapping.inputs["Rotation"].default_value = (0.0, 0.0, float(spec.get("rotation", 0.0)))
    nt.links.new(coord.outputs["Generated"], mapping.inputs["Vector"])
    nt.links.new(mapping.outputs["Vector"], env.inputs["Vector"])
    strength = float(spec.get("strength", 1.0))
    bg_strength = float(spec.get("background_strength", strength))
    if abs(bg_strength - strength) < 1e-9:
        nt.links.new(env.outputs["Color"], bg.inputs["Color"])
        bg.inputs["Strength"].default_value = strength
        return
    # Light with `strength`, show the camera `background_strength` (Light Path: Is Camera Ray).
    out = nt.nodes["World Output"]
    bg.inputs["Strength"].default_value = strength
    nt.links.new(env.outputs["Color"], bg.inputs["Color"])
    bg2 = nt.nodes.new("ShaderNodeBackground")
    bg2.inputs["Strength"].default_value = bg_strength
    nt.links.new(env.outputs["Color"], bg2.inputs["Color"])
    lp = nt.nodes.new("ShaderNodeLightPath")
    mix = nt.nodes.new("ShaderNodeMixShader")
    nt.links.new(lp.outputs["Is Camera Ray"], mix.inputs["Fac"])
    nt.links.new(bg.outputs["Background"], mix.inputs[1])
    nt.links.new(bg2.outputs["Background"], mix.inputs[2])
    nt.links.new(mix.outputs["Shader"], out.inputs["Surface"])


def _camera(scene, spec: dict):
    import bpy

    W, H = int(_need(spec, "width", "scene")), int(_need(spec, "height", "scene"))
    K = _need(spec, "intrinsics", "scene")
    fx, fy, cx, cy = (float(_need(K, k, "intrinsics")) for k in ("fx", "fy", "cx", "cy"))
    if abs(fx - fy) > 1e-6 * fx:
        raise SceneError(f"intrinsics: Blender needs square pixels (fx == fy), got fx={fx}, fy={fy}")
    cam_data = bpy.data.cameras.new("camera")
    cam_data.sensor_fit = "HORIZONTAL"
    cam_data.sensor_width = 36.0
    cam_data.lens = fx * cam_data.sensor_width / W
    cam_data.shift_x = (W / 2.0 - cx) / W
    cam_data.shift_y = (cy - H / 2.0) / W
    cam_data.clip_start = 0.01
    cam_data.clip_end = 200.0
    cam = bpy.data.objects.new("camera", cam_data)
    scene.collection.objects.link(cam)
    scene.camera = cam
    scene.render.resolution_x = W
    scene.render.resolution_y = H
    scene.render.resolution_percentage = 100
    scene.render.pixel_aspect_x = scene.render.pixel_aspect_y = 1.0
    return cam


def build(spec: dict, scene_dir: str):
    """Build the Blender scene of ``spec`` (mesh paths relative to ``scene_dir``); returns the camera."""
    import bpy

    if int(spec.get("version", 0)) != 1:
        raise SceneError(f"version: expected 1, got {spec.get('version')!r}")
    scene = _reset_scene()
    scene.render.engine = "CYCLES"
    cy = scene.cycles
    cy.device = "CPU"
    cy.samples = int(spec.get("samples", 16))
    cy.use_adaptive_sampling = True
    cy.adaptive_threshold = 0.02
    cy.seed = int(spec.get("seed", 0))
    cy.max_bounces = int(spec.get("max_bounces", 6))
    cy.diffuse_bounces = min(cy.max_bounces, 3)
    cy.glossy_bounces = min(cy.max_bounces, 3)
    cy.transmission_bounces = cy.max_bounces
    cy.transparent_max_bounces = 2
    cy.caustics_reflective = cy.caustics_refractive = False
    cy.sample_clamp_indirect = 10.0
    cy.use_denoising = bool(spec.get("denoise", True))
    if cy.use_denoising:
        cy.denoiser = "OPENIMAGEDENOISE"
        cy.denoising_input_passes = "RGB_ALBEDO_NORMAL"
        cy.denoising_prefilter = "FAST"
    threads = int(spec.get("threads", 0))
    scene.render.threads_mode = "FIXED" if threads > 0 else "AUTO"
    if threads > 0:
        scene.render.threads = threads
    scene.render.use_persistent_data = True
    scene.render.film_transparent = False
    scene.view_settings.view_transform = "AgX"
    scene.view_settings.exposure = float(spec.get("exposure", 0.0))
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGB"
    scene.render.image_settings.color_depth = "8"
    cam = _camera(scene, spec)
    _world(_need(spec, "world", "scene"))
    for i, o in enumerate(_need(spec, "objects", "scene")):
        where = f"objects[{i}]"
        ob = _import_ply(os.path.join(scene_dir, _need(o, "mesh", where)), where)
        _check_bounds(ob, o.get("bounds"), where)
        ob.matrix_world = _matrix(_need(o, "matrix_world", where), where + ".matrix_world")
        ob.data.materials.clear()
        ob.data.materials.append(_material(_need(o, "material", where), f"mat{i}", where + ".material"))
        if o.get("smooth", True):
            for p in ob.data.polygons:
                p.use_smooth = True
    g = spec.get("ground")
    if g is not None:
        sx, sy = _need(g, "size", "ground")
        t = float(g.get("thickness", 0.02))
        top = _material(_need(g, "material", "ground"), "ground", "ground.material")
        _box("ground", (sx, sy, t), (g.get("center", [0, 0])[0], g.get("center", [0, 0])[1], -t / 2), top)
        for k, leg in enumerate(g.get("legs") or []):
            _cylinder(f"leg{k}", float(leg["radius"]), float(leg["z0"]), -t, leg["xy"],
                      _material(leg["material"], f"leg{k}", f"ground.legs[{k}].material"))
        fl = g.get("floor")
        if fl is not None:
            z = float(_need(fl, "z", "ground.floor"))
            fsize = fl.get("size", [40.0, 40.0])
            _box("floor", (fsize[0], fsize[1], 0.02), (0, 0, z - 0.01),
                 _material(_need(fl, "material", "ground.floor"), "floor", "ground.floor.material"))
    for i, light in enumerate(spec.get("lights", [])):
        where = f"lights[{i}]"
        ld = bpy.data.lights.new(f"light{i}", type=light.get("type", "AREA"))
        ld.energy = float(_need(light, "energy", where))
        ld.color = light.get("color", [1.0, 1.0, 1.0])
        if ld.type == "AREA":
            ld.size = float(light.get("size", 0.5))
        lo = bpy.data.objects.new(f"light{i}", ld)
        scene.collection.objects.link(lo)
        lo.location = _need(light, "location", where)
        direction = lo.location.normalized()
        lo.rotation_euler = direction.to_track_quat("Z", "Y").to_euler()
    return scene, cam


def render(scene_path: str, out_dir: str) -> dict:
    """Render every camera of the scene at ``scene_path`` into ``out_dir``; returns the log."""
    import bpy

    with open(scene_path) as f:
        try:
            spec = json.load(f)
        except json.JSONDecodeError as exc:
            raise SceneError(f"{scene_path}: not JSON ({exc})") from exc
    scene, cam = build(spec, os.path.dirname(os.path.abspath(scene_path)))
    os.makedirs(out_dir, exist_ok=True)
    cams = _need(spec, "cameras", "scene")
    seconds = []
    for i, values in enumerate(cams):
        final = os.path.join(out_dir, f"frame_{i:04d}.png")
        if os.path.exists(final):
            continue
        cam.matrix_world = _matrix(values, f"cameras[{i}]")
        scene.cycles.seed = int(spec.get("seed", 0)) * 1000 + i
        tmp = os.path.join(out_dir, f"frame_{i:04d}.tmp.png")
        scene.render.filepath = tmp
        t0 = time.perf_counter()
        bpy.ops.render.render(write_still=True)
        seconds.append(time.perf_counter() - t0)
        os.replace(tmp, final)
    log = {"blender": bpy.app.version_string, "frames": len(cams), "rendered": len(seconds),
           "seconds": seconds, "samples": scene.cycles.samples,
           "size": [scene.render.resolution_x, scene.render.resolution_y]}
    with open(os.path.join(out_dir, "render_log.json.tmp"), "w") as f:
        json.dump(log, f)
    os.replace(os.path.join(out_dir, "render_log.json.tmp"), os.path.join(out_dir, "render_log.json"))
    return log


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print("usage: blender_render.py SCENE.json OUT_DIR", file=sys.stderr)
        return 2
    try:
        import bpy  # noqa: F401
    except ImportError:
        print("blender_render.py: the 'bpy' module is missing from this Python "
              f"({sys.executable}); run `make photoreal-env`", file=sys.stderr)
        return 3
    try:
        log = render(argv[0], argv[1])
    except SceneError as exc:
        print(f"blender_render.py: {argv[0]}: {exc}", file=sys.stderr)
        return 2
    s = log["seconds"]
    print(json.dumps({"rendered": log["rendered"], "s_per_frame": (sum(s) / len(s)) if s else None}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

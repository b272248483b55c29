"""A photoreal check that training never sees: held-out shapes, materials and HDR worlds,
path-traced with Blender's Cycles (CPU), written as Objectron records (test split only).

``scene`` plans videos and writes scene descriptions (pure numpy); ``blender_render`` is the
standalone Blender-side script (run by the bpy virtual environment, never imported here);
``generate`` drives both and writes the shards. See ``docs/photoreal.md``.
"""

from catpose.data.photoreal.generate import (
    BlenderNotFound,
    PhotorealConfig,
    find_bpy_python,
    generate_photoreal,
)
from catpose.data.photoreal.scene import (
    PhotorealVideo,
    annotate,
    build_video,
    heldout_object,
    scene_description,
    write_scene,
)

__all__ = [
    "BlenderNotFound",
    "PhotorealConfig",
    "PhotorealVideo",
    "annotate",
    "build_video",
    "find_bpy_python",
    "generate_photoreal",
    "heldout_object",
    "scene_description",
    "write_scene",
]

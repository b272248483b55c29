"""Synthetic Objectron-style data: procedural objects of all 9 categories, rendered on the CPU.

Public API::

    generate_video(category, instance_seed, video_seed, n_frames, size=(W, H)) -> list[Sample]
    render_instance_views(category, instance_seed, n_views, size=(W, H), seed=0) -> list[Sample]
    instance_seed(split, index, seed=0) -> int          # split-disjoint instance seeds
    make_object(category, instance_seed) -> ObjectModel  # the procedural mesh + tight box
    SynthConfig(...), generate_dataset(config, out, workers=2) -> dict   # sharded, resumable
    contact_sheet(categories, per_category, size, seed) -> (H, W, 3) uint8

Rendering uses moderngl on EGL (Mesa llvmpipe headless); see ``docs/synthetic.md``.
"""

from __future__ import annotations

from catpose.data.synth.generate import SynthConfig, UserMesh, generate_dataset, plan, split_counts
from catpose.data.synth.render import RendererUnavailableError, get_renderer
from catpose.data.synth.scene import SceneOptions
from catpose.data.synth.shapes import FAMILIES, ObjectModel, make_object
from catpose.data.synth.video import (
    VideoSpec,
    generate_video,
    instance_id,
    instance_seed,
    render_instance_views,
    split_of_instance_seed,
)

__all__ = [
    "FAMILIES",
    "ObjectModel",
    "RendererUnavailableError",
    "SceneOptions",
    "SynthConfig",
    "UserMesh",
    "VideoSpec",
    "contact_sheet",
    "generate_dataset",
    "generate_video",
    "get_renderer",
    "instance_id",
    "instance_seed",
    "make_object",
    "plan",
    "render_instance_views",
    "split_counts",
    "split_of_instance_seed",
]


def __getattr__(name: str):
    if name == "contact_sheet":
        from catpose.data.synth.preview import contact_sheet

        return contact_sheet
    raise AttributeError(f"module 'catpose.data.synth' has no attribute {name!r}")

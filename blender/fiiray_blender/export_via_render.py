"""Exports that see the scene as a render does (render visibility and subdivision levels)."""

from __future__ import annotations

from pathlib import Path

import bpy

from .engine import ExportRequest, FiirayRenderEngine
from .export_scene import ExportResult, export_scene


def export_with_render_settings(
    scene: bpy.types.Scene, folder: Path, spp: int | None = None
) -> ExportResult:
    """Run the render pipeline with fiiRay selected, exporting instead of rendering."""
    if scene.camera is None:
        # Blender refuses to render without a camera, before any engine runs.
        return export_scene(folder, bpy.context.evaluated_depsgraph_get(), spp)
    engine = scene.render.engine
    scene.render.engine = FiirayRenderEngine.bl_idname
    ExportRequest.folder, ExportRequest.spp, ExportRequest.result = folder, spp, None
    ExportRequest.failure = None
    try:
        bpy.ops.render.render(scene=scene.name)
    finally:
        ExportRequest.folder = None
        scene.render.engine = engine
    if ExportRequest.failure is not None:
        raise ExportRequest.failure
    if ExportRequest.result is None:
        raise RuntimeError("the render pipeline did not run the fiiRay exporter")
    return ExportRequest.result

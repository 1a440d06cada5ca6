"""The fiiRay panel in the Render properties, and File > Export > fiiRay."""

from __future__ import annotations

from pathlib import Path

import bpy
from bpy_extras.io_utils import ExportHelper

from .export_via_render import export_with_render_settings


class FIIRAY_PT_render(bpy.types.Panel):
    bl_label = "fiiRay"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "render"
    COMPAT_ENGINES = {"FIIRAY"}

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        return context.engine in cls.COMPAT_ENGINES

    def draw(self, context: bpy.types.Context) -> None:
        settings = context.scene.fiiray
        layout = self.layout
        layout.prop(settings, "integrator")
        layout.prop(settings, "samples")
        layout.prop(settings, "seed")
        layout.prop(settings, "target")


class FIIRAY_OT_export(bpy.types.Operator, ExportHelper):
    """Export the scene as a fiiRay scene folder (scene.xml, meshes, textures)"""

    bl_idname = "export_scene.fiiray"
    bl_label = "Export fiiRay"
    filename_ext = ""
    use_filter_folder = True

    def execute(self, context: bpy.types.Context) -> set[str]:
        folder = Path(self.filepath)
        result = export_with_render_settings(context.scene, folder)
        for warning in result.report.warnings:
            self.report({"WARNING"}, warning)
        if result.report.errors:
            self.report({"ERROR"}, "; ".join(result.report.errors))
            return {"CANCELLED"}
        self.report({"INFO"}, f"exported {result.objects} objects to {result.scene_file}")
        return {"FINISHED"}


def menu_export(self: bpy.types.Menu, context: bpy.types.Context) -> None:
    self.layout.operator(FIIRAY_OT_export.bl_idname, text="fiiRay (scene folder)")


def engine_panels() -> list[type]:
    """Blender's own panels that apply to fiiRay as they are (dimensions, output, camera...)."""
    names = (
        "RENDER_PT_format",
        "RENDER_PT_output",
        "DATA_PT_lens",
        "DATA_PT_camera",
        "DATA_PT_camera_dof",
        "DATA_PT_light",
        "DATA_PT_context_light",
        "WORLD_PT_context_world",
        "MATERIAL_PT_preview",
    )
    return [getattr(bpy.types, n) for n in names if hasattr(bpy.types, n)]

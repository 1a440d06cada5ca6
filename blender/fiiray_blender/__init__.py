"""fiiRay for Blender: export scenes to fiiRay and render them locally or on a fiiRay farm.

The add-on talks to fiiRay only through files, the `fiiray` command and the farm's HTTP API."""

from __future__ import annotations

import bpy

from .engine import FiirayRenderEngine
from .properties import FiirayPreferences, FiiraySceneSettings
from .ui import FIIRAY_OT_export, FIIRAY_PT_render, engine_panels, menu_export

CLASSES = (
    FiiraySceneSettings,
    FiirayPreferences,
    FiirayRenderEngine,
    FIIRAY_OT_export,
    FIIRAY_PT_render,
)


def register() -> None:
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Scene.fiiray = bpy.props.PointerProperty(type=FiiraySceneSettings)
    bpy.types.TOPBAR_MT_file_export.append(menu_export)
    for panel in engine_panels():
        panel.COMPAT_ENGINES.add(FiirayRenderEngine.bl_idname)


def unregister() -> None:
    for panel in engine_panels():
        panel.COMPAT_ENGINES.discard(FiirayRenderEngine.bl_idname)
    bpy.types.TOPBAR_MT_file_export.remove(menu_export)
    del bpy.types.Scene.fiiray
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)

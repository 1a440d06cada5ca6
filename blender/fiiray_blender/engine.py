"""fiiRay as a Blender render engine: F12 exports the render depsgraph to a temporary folder
and renders it with the local fiiray command or on a farm, showing the farm's converging
preview; Esc cancels (the farm job too)."""

from __future__ import annotations

import tempfile
from pathlib import Path

import bpy
import numpy as np

from .export_camera import image_size
from .export_scene import export_scene
from .farm_client import FarmError
from .render_job import RenderTarget, render_exported
from .render_local import RenderError


def read_pixels(path: Path, width: int, height: int) -> np.ndarray:
    """An image file's pixels as a render pass wants them: RGBA rows from the bottom up."""
    image = bpy.data.images.load(str(path), check_existing=False)
    try:
        if tuple(image.size) != (width, height):
            raise RenderError(
                f"the rendered image is {image.size[0]}x{image.size[1]}, not {width}x{height}"
            )
        pixels = np.empty(width * height * 4, np.float32)
        image.pixels.foreach_get(pixels)
    finally:
        bpy.data.images.remove(image)
    return pixels.reshape(-1, 4)


class ExportRequest:
    """Set by export commands: the next render exports to `folder` and renders nothing.
    Going through the render pipeline gives the render depsgraph (render visibility, render
    subdivision levels), which Python cannot otherwise ask for."""

    folder: Path | None = None
    spp: int | None = None
    result = None
    failure: Exception | None = None


def render_target(context: bpy.types.Context, scene: bpy.types.Scene) -> RenderTarget:
    prefs = (
        context.preferences.addons[__package__].preferences
        if __package__ in context.preferences.addons
        else None
    )
    farm = scene.fiiray.target == "FARM"
    return RenderTarget(
        fiiray=prefs.fiiray_path if prefs else "",
        farm=(prefs.farm_url if prefs else "") if farm else "",
        token=(prefs.farm_token if prefs else "") if farm else "",
        threads=scene.render.threads if scene.render.threads_mode == "FIXED" else 0,
    )


class FiirayRenderEngine(bpy.types.RenderEngine):
    bl_idname = "FIIRAY"
    bl_label = "fiiRay"
    bl_use_preview = False
    bl_use_postprocess = True

    # Overridden by the headless command line (render --farm/--fiiray).
    target_override: RenderTarget | None = None
    spp_override: int | None = None
    # What stopped the last render, for the command line (Blender's report is for the UI).
    last_errors: list[str] = []

    def render(self, depsgraph: bpy.types.Depsgraph) -> None:
        if ExportRequest.folder is not None:
            try:
                ExportRequest.result = export_scene(
                    ExportRequest.folder, depsgraph, ExportRequest.spp
                )
            except Exception as e:  # noqa: BLE001 - handed to the caller, Blender would only log it
                ExportRequest.failure = e
            return
        FiirayRenderEngine.last_errors = []
        scene = depsgraph.scene
        width, height = image_size(scene)
        with tempfile.TemporaryDirectory(prefix="fiiray-") as tmp:
            exported = export_scene(Path(tmp) / "scene", depsgraph, self.spp_override)
            for warning in exported.report.warnings:
                self.report({"WARNING"}, warning)
            if exported.report.errors:
                self._fail("; ".join(exported.report.errors))
                return
            output = Path(tmp) / "render.exr"
            target = self.target_override or render_target(bpy.context, scene)

            def show(path: Path) -> None:
                result = self.begin_result(0, 0, width, height)
                result.layers[0].passes["Combined"].rect = read_pixels(path, width, height)
                self.end_result(result)

            def progress(fraction: float) -> None:
                self.update_progress(fraction)

            try:
                render_exported(
                    exported.scene_file,
                    output,
                    target,
                    self.spp_override,
                    name=Path(bpy.data.filepath).stem or "untitled",
                    progress=progress,
                    preview=show,
                    cancelled=self.test_break,
                )
            except (RenderError, FarmError) as e:
                self._fail(str(e))
                return
            show(output)

    def _fail(self, message: str) -> None:
        FiirayRenderEngine.last_errors.append(message)
        self.report({"ERROR"}, message)

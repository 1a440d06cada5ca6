"""The scene's active camera and image size as fiiRay's <camera> and <renderSettings>.

Blender's field of view is along the sensor-fit axis; fiiRay's `angle` is vertical:
vertical = 2 atan(tan(fit / 2) · height / width) when the fit axis is horizontal."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import bpy

from . import xml_scene
from .report import ExportReport
from .xml_scene import SceneDocument


def image_size(scene: bpy.types.Scene) -> tuple[int, int]:
    """Pixels after the resolution percentage, rounded down as Blender does."""
    r = scene.render
    return (
        max(1, r.resolution_x * r.resolution_percentage // 100),
        max(1, r.resolution_y * r.resolution_percentage // 100),
    )


def _horizontal_fit(camera: bpy.types.Camera, width: int, height: int) -> bool:
    if camera.sensor_fit == "AUTO":
        return width >= height
    return camera.sensor_fit == "HORIZONTAL"


def vertical_fov(camera: bpy.types.Camera, width: int, height: int) -> float:
    """The vertical field of view in degrees."""
    if _horizontal_fit(camera, width, height):
        half = math.atan(camera.sensor_width / (2 * camera.lens))
        return math.degrees(2 * math.atan(math.tan(half) * height / width))
    sensor = camera.sensor_width if camera.sensor_fit == "AUTO" else camera.sensor_height
    return math.degrees(2 * math.atan(sensor / (2 * camera.lens)))


def export_camera(
    document: SceneDocument,
    scene: bpy.types.Scene,
    depsgraph: bpy.types.Depsgraph,
    report: ExportReport,
) -> bool:
    """Write <camera>; False (with an error) when the scene has no camera."""
    if scene.camera is None:
        report.error(
            "the scene has no active camera: add one (Add > Camera) "
            "and make it active (Ctrl Numpad 0)"
        )
        return False
    obj = scene.camera.evaluated_get(depsgraph)
    camera = obj.data
    if obj.type != "CAMERA":
        report.error(f"the active camera '{obj.name}' is a {obj.type.lower()}, not a camera")
        return False
    width, height = image_size(scene)
    mw = obj.matrix_world
    scale = mw.to_scale()
    if max(scale) - min(scale) > 1e-4 * max(scale):
        report.warn(f"camera '{obj.name}' is scaled unevenly; its scale is ignored")
    position = mw.translation
    forward = -mw.col[2].xyz.normalized()
    up = mw.col[1].xyz.normalized()
    element = document.section("camera")
    unit = scene.unit_settings.scale_length or 1.0
    # Blender's shift is a fraction of the sensor-fit side; fiiRay's is in image heights.
    fit_side = width / height if _horizontal_fit(camera, width, height) else 1.0
    shift = (camera.shift_x * fit_side, camera.shift_y * fit_side)
    if camera.type == "PANO":
        report.warn(
            f"camera '{obj.name}': panoramic cameras are not supported; rendered as perspective"
        )
    if camera.type == "ORTHO":
        xml_scene.text(element, "type", "orthographic")
        half = camera.ortho_scale / 2
        if _horizontal_fit(camera, width, height):
            half *= height / width
        xml_scene.vector(element, "pos", position)
        xml_scene.vector(element, "lookAt", position + forward)
        xml_scene.vector(element, "up", up)
        xml_scene.text(element, "scale", half)
        _shift(element, shift)
        return True
    dof = camera.dof
    xml_scene.text(element, "type", "thinlens" if dof.use_dof else "pinhole")
    xml_scene.vector(element, "pos", position)
    xml_scene.vector(element, "lookAt", position + forward)
    xml_scene.vector(element, "up", up)
    xml_scene.text(element, "angle", vertical_fov(camera, width, height))
    _shift(element, shift)
    if dof.use_dof:
        distance = dof.focus_distance
        if dof.focus_object is not None:
            target = dof.focus_object.evaluated_get(depsgraph).matrix_world.translation
            distance = max((target - position).dot(forward), 1e-6)
        if dof.aperture_blades >= 3:
            report.warn(f"camera '{obj.name}': a polygonal aperture is rendered round")
        xml_scene.text(element, "focusDistance", max(distance, 1e-6))
        xml_scene.text(element, "fstop", dof.aperture_fstop)
        xml_scene.text(element, "focalLength", camera.lens / 1000 / unit)
    return True


def _shift(element: ET.Element, shift: tuple[float, float]) -> None:
    for tag, value in zip(("shiftX", "shiftY"), shift, strict=True):
        if value != 0:
            xml_scene.text(element, tag, value)


def export_render_settings(
    document: SceneDocument, scene: bpy.types.Scene, spp: int | None = None
) -> None:
    """Image size, samples, depth, filter, integrator and seed, from Cycles' settings where
    Blender has them and from the fiiRay panel otherwise."""
    r = scene.render
    settings = document.section("renderSettings")
    xml_scene.text(settings, "imageWidth", r.resolution_x)
    xml_scene.text(settings, "imageHeight", r.resolution_y)
    xml_scene.text(settings, "resolutionPercentage", r.resolution_percentage)
    props = getattr(scene, "fiiray", None)
    cycles = getattr(scene, "cycles", None)
    samples = spp or (props.samples if props is not None and props.samples > 0 else None)
    samples = samples or (cycles.samples if cycles is not None else 64)
    xml_scene.text(settings, "spp", samples)
    # fiiRay counts path segments: a camera ray is 1, direct light at the first hit needs 2.
    bounces = cycles.max_bounces if cycles is not None else 7
    xml_scene.text(settings, "maxDepth", min(bounces + 1, 1024))
    xml_scene.text(settings, "integrator", props.integrator if props is not None else "path")
    xml_scene.text(settings, "seed", props.seed if props is not None else 0)
    if cycles is not None:
        kind = {"BOX": "box", "GAUSSIAN": "gauss", "BLACKMAN_HARRIS": "blackman-harris"}[
            cycles.pixel_filter_type
        ]
        # Cycles' filter_width is the support's width; its Blackman-Harris window spans twice it.
        radius = {
            "box": 0.5,
            "gauss": cycles.filter_width / 2,
            "blackman-harris": cycles.filter_width,
        }[kind]
        settings.append(
            settings.makeelement("filter", {"type": kind, "radius": xml_scene.number(radius)})
        )

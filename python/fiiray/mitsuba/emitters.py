"""Mitsuba emitters -> fiiRay lights, emitter materials and environments.

- ``area`` (radiance) in a shape -> an ``emitter`` material (one-sided, as Mitsuba's) whose
  ``color`` is the shape's diffuse reflectance (black without a bsdf, as in Mitsuba);
- ``point`` (intensity; position or to_world) -> ``point`` light;
- ``spot`` (intensity, cutoff_angle, beam_width, texture, to_world: axis +z) -> ``spot`` light
  with Mitsuba's falloff;
- ``directional`` (irradiance; direction or to_world's +z) -> ``directional`` light;
- ``constant`` (radiance) -> a constant environment;
- ``envmap`` (filename, scale, to_world) -> an image environment, turned from Mitsuba's map
  frame to fiiRay's.

Colours given as spectra are converted as emissions (see :mod:`fiiray.mitsuba.spectra`).
A spot's ``texture`` becomes the fiiRay spot's projected ``pattern``, turned upright by ``up``.
``projector`` (irradiance texture, scale, fov / focal_length as the perspective sensor reads
them, to_world) becomes fiiRay's projector: both show the image upright as seen from the lamp,
with to_world's +y up; Mitsuba's irradiance on the plane at unit distance is pi * scale *
texture, so fiiRay's ``irradiance`` is pi * scale. An area emitter's radiance may be a texture;
other emitters' constants may not.

Environment maps: Mitsuba's lat-long map has its top row at +y, u = 0.25 toward +x and
u = 0.5 toward +z (before ``to_world``); fiiRay's (Blender's) has its top row at +z, its
middle column toward +x and u = 0.25 toward +y. :data:`MITSUBA_ENVMAP_FRAME` holds Mitsuba's
axes in fiiRay's map frame, so fiiRay's rotation is ``to_world @ MITSUBA_ENVMAP_FRAME^T``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from fiiray.errors import did_you_mean
from fiiray.image_input import ImageInputError, read_environment_map
from fiiray.mitsuba import sensors, textures
from fiiray.mitsuba.plugin import Plugin
from fiiray.mitsuba.xml_reader import Node
from fiiray.scene_loader import EnvironmentImage, LightSpec, MaterialSpec, TextureRef

if TYPE_CHECKING:
    from fiiray.mitsuba.importer import MitsubaImporter

__all__ = ["EMITTER_TYPES", "MITSUBA_ENVMAP_FRAME", "area_material", "import_emitter"]

EMITTER_TYPES = ("area", "point", "spot", "directional", "constant", "envmap", "projector")
# Mitsuba's envmap axes (columns: its x, y, z) in fiiRay's environment-map frame.
MITSUBA_ENVMAP_FRAME = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
_UNSUPPORTED = {
    "sunsky": "fiiRay's sky is its own model (use a fiiRay scene's <environment type=\"sky\">)",
    "skysun": "fiiRay's sky is its own model (use a fiiRay scene's <environment type=\"sky\">)",
    "directionalarea": "fiiRay has no directional area emitter",
}


def _emitted(imp: MitsubaImporter, plugin: Plugin, name: str) -> tuple[float, float, float]:
    node = plugin.property_node(name)
    if node is not None and imp.resolve(node).tag == "texture":
        raise node.error(
            f"a textured {name} ({plugin.describe()}) is not supported by fiiRay; give a "
            "constant <rgb> or <spectrum>"
        )
    return textures.constant_color(plugin, name, (1.0, 1.0, 1.0), emitter=True)


def area_material(imp: MitsubaImporter, node: Node, bsdf: Node | None, shape: Node) -> str:
    """The emitter material of a shape with an area emitter ``node``."""
    from fiiray.mitsuba import bsdfs

    node = imp.resolve(node)
    plugin = Plugin(node, imp.resolve)
    if plugin.type != "area":
        raise node.error(
            f"a shape's emitter must be of type 'area', not '{plugin.type}'; declare other "
            "emitters at the top of the scene"
        )
    radiance = textures.color_param(imp, plugin, "radiance", 1.0, emitter=True)
    plugin.finish(("radiance",))
    color = (0.0, 0.0, 0.0)
    if bsdf is not None:
        inner = imp.resolve(bsdf)
        if inner.attrib.get("type") == "twosided":
            wrapped = [imp.resolve(c) for c in inner.children if c.tag in ("bsdf", "ref")]
            inner = wrapped[0] if len(wrapped) == 1 else inner
        material = imp.materials[bsdfs.import_bsdf(imp, inner)]
        if material.type != "diffuse" or not isinstance(material.params["color"], tuple):
            raise bsdf.error(
                "an area emitter's shape may have only a diffuse bsdf with a constant "
                "reflectance in fiiRay (its emitter material reflects diffusely)"
            )
        color = material.params["color"]
    name = imp.unique_name(node, f"area-{shape.line}")
    imp.materials[name] = MaterialSpec(
        name, "emitter", {"radiance": radiance, "color": color}, imp.origin(node)
    )
    return name


def _position_direction(
    plugin: Plugin, *, position: bool, direction: bool
) -> tuple[np.ndarray, np.ndarray]:
    to_world = plugin.transform("to_world")
    origin = to_world[:3, 3].copy()
    axis = to_world[:3, :3] @ np.array([0.0, 0.0, 1.0])
    if position and plugin.has("position"):
        if plugin.has("to_world"):
            raise plugin.node.error("give position or to_world, not both")
        origin = np.array(plugin.point("position", None))
    if direction and plugin.has("direction"):
        if plugin.has("to_world"):
            raise plugin.node.error("give direction or to_world, not both")
        axis = np.array(plugin.point("direction", None))
    if not np.linalg.norm(axis) > 0:
        raise plugin.node.error("the emitter's direction is zero")
    return origin, axis / np.linalg.norm(axis)


def _projector(imp: MitsubaImporter, plugin: Plugin) -> dict[str, object]:
    pattern = textures.color_param(imp, plugin, "irradiance", 1.0, emitter=True)
    width = height = 1  # a constant: Mitsuba's one-texel resolution
    if isinstance(pattern, TextureRef):
        pixels = imp.textures[pattern.name].pixels
        if pixels is not None:
            height, width = pixels.shape[:2]
    half_height = math.tan(math.radians(sensors.vertical_fov(plugin, width, height)) / 2)
    fov = math.degrees(2 * math.atan(half_height * width / height))
    scale = plugin.float("scale", 1.0)
    if not scale >= 0:
        raise plugin.node.error("a projector's scale must be >= 0")
    frame = plugin.transform("to_world")
    if np.linalg.det(frame[:3, :3]) < 0:
        raise (plugin.property_node("to_world") or plugin.node).error(
            "a projector's to_world mirrors its frame; fiiRay's projection cannot: use a rotation"
        )
    axis, up = frame[:3, 2], frame[:3, 1]
    plugin.finish(("irradiance", "scale", "to_world", "fov", "fov_axis", "focal_length"))
    return {
        "position": tuple(frame[:3, 3]),
        "direction": tuple(axis / np.linalg.norm(axis)),
        "up": tuple(up / np.linalg.norm(up)),
        "irradiance": (math.pi * scale,) * 3,
        "pattern": pattern,
        "fov": fov,
        "aspect": width / height,
    }


def _spot_texture_up(plugin: Plugin) -> np.ndarray:
    """fiiRay's `up` for a Mitsuba spot's texture. Mitsuba looks the texture up at
    uv = 1/2 + (x, y) / (2 z tan cutoff) in to_world's frame, with v running down the image;
    fiiRay's spot shows its image upright around `up`, v running up: so `up` is to_world's -y,
    and fiiRay's right, axis x up, is then to_world's x (for frames that are not mirrored)."""
    frame = plugin.transform("to_world")[:3, :3]
    if np.linalg.det(frame) < 0:
        raise plugin.node.error(
            "a textured spot's to_world mirrors its frame; fiiRay's projection cannot: use a "
            "rotation"
        )
    return -frame[:, 1] / np.linalg.norm(frame[:, 1])


def _environment_image(imp: MitsubaImporter, plugin: Plugin) -> EnvironmentImage:
    node = plugin.node
    candidate, resolved, where = imp.plugin_file(plugin, "environment map")
    try:
        texels = read_environment_map(resolved)
    except ImageInputError as error:
        raise where.error(str(error)) from None
    scale = plugin.float("scale", 1.0)
    if not scale > 0:
        raise node.error("an envmap's scale must be > 0")
    to_world = plugin.transform("to_world")
    rotation = to_world[:3, :3]
    if not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-4) or np.linalg.det(rotation) < 0:
        raise node.error(
            "an envmap's to_world must be a rotation (no scale, mirror or shear) in fiiRay"
        )
    plugin.finish(("filename", "scale", "to_world"))
    return EnvironmentImage(
        texels,
        scale,
        rotation @ MITSUBA_ENVMAP_FRAME.T,
        candidate,
        imp.origin(node),
        rows_at_poles=True,
    )


def import_emitter(imp: MitsubaImporter, node: Node) -> None:
    plugin = Plugin(node, imp.resolve)
    kind = plugin.type
    if kind in _UNSUPPORTED:
        raise node.error(f"the Mitsuba emitter '{kind}' is not supported: {_UNSUPPORTED[kind]}")
    if kind not in EMITTER_TYPES:
        hint = did_you_mean(kind, EMITTER_TYPES)
        raise node.error(
            f"unknown emitter type '{kind}'; {hint}fiiRay imports: {', '.join(EMITTER_TYPES)}"
        )
    if kind == "area":
        raise node.error("an area emitter belongs inside the <shape> that emits; move it there")
    origin = imp.origin(node)
    if kind in ("constant", "envmap"):
        if imp.environment_node is not None:
            raise node.error(
                "the scene has two environment emitters (constant or envmap; the first on line "
                f"{imp.environment_node.line}); fiiRay holds one: keep one"
            )
        imp.environment_node = node
        if kind == "constant":
            imp.environment = _emitted(imp, plugin, "radiance")
            plugin.finish(("radiance",))
        else:
            imp.environment_image = _environment_image(imp, plugin)
        return
    if kind == "point":
        position, _ = _position_direction(plugin, position=True, direction=False)
        intensity = _emitted(imp, plugin, "intensity")
        plugin.finish(("position", "to_world", "intensity"))
        imp.lights.append(
            LightSpec("point", {"position": tuple(position), "intensity": intensity}, origin)
        )
    elif kind == "spot":
        position, axis = _position_direction(plugin, position=False, direction=False)
        cutoff = plugin.float("cutoff_angle", 20.0)
        beam = plugin.float("beam_width", cutoff * 0.75)
        intensity = _emitted(imp, plugin, "intensity")
        params: dict[str, object] = {
            "position": tuple(position),
            "direction": tuple(axis),
            "intensity": intensity,
            "cutoffAngle": cutoff,
            "beamWidth": min(beam, cutoff),
        }
        if plugin.has("texture"):
            params["pattern"] = textures.color_param(imp, plugin, "texture", 1.0, emitter=True)
            params["up"] = tuple(_spot_texture_up(plugin))
        plugin.finish(("to_world", "intensity", "cutoff_angle", "beam_width", "texture"))
        imp.lights.append(LightSpec("spot", params, origin))
    elif kind == "projector":
        imp.lights.append(LightSpec("projector", _projector(imp, plugin), origin))
    elif kind == "directional":
        _, axis = _position_direction(plugin, position=False, direction=True)
        irradiance = _emitted(imp, plugin, "irradiance")
        plugin.finish(("direction", "to_world", "irradiance"))
        imp.lights.append(
            LightSpec("directional", {"direction": tuple(axis), "irradiance": irradiance}, origin)
        )

"""The scene's World as fiiRay's <environment>: a colour, or an Environment Texture (HDRI).

Blender's Mapping node on the world turns the direction looked up, tex(R d); fiiRay's
<rotate> turns the map itself, so the export writes R's inverse: the Euler angles negated, in
reverse order."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import bpy

from . import xml_scene
from .export_textures import TextureExporter
from .node_graph import constant, linked_output, output_node
from .report import ExportReport
from .xml_scene import SceneDocument


def export_world(
    document: SceneDocument, scene: bpy.types.Scene, textures: TextureExporter, report: ExportReport
) -> None:
    world = scene.world
    environment = document.section("environment")
    if world is None:
        environment.set("type", "black")
        return
    where = f"world '{world.name}'"
    tree = world.node_tree
    output = output_node(tree, "ShaderNodeOutputWorld") if tree is not None else None
    if output is None:
        _constant(environment, tuple(world.color))
        return
    surface = linked_output(output.inputs["Surface"])
    if surface is None:
        environment.set("type", "black")
        return
    node = surface.node
    if node.bl_idname != "ShaderNodeBackground":
        report.warn(f"{where}: surface shader {node.bl_label} is not supported; black used")
        environment.set("type", "black")
        return
    strength = constant(node.inputs["Strength"])
    if linked_output(node.inputs["Strength"]) is not None:
        report.warn(f"{where}: a linked Strength is not supported; {strength:g} used")
    source = linked_output(node.inputs["Color"])
    if source is None:
        rgb = constant(node.inputs["Color"])
        _constant(environment, tuple(c * strength for c in rgb))  # type: ignore[union-attr]
        return
    feeder = source.node
    if feeder.bl_idname == "ShaderNodeTexEnvironment" and feeder.image is not None:
        path = textures.image_file(feeder.image, where)
        if path is not None:
            if feeder.projection != "EQUIRECTANGULAR":
                report.warn(
                    f"{where}: environment projection {feeder.projection} "
                    f"is read as equirectangular"
                )
            environment.set("type", "image")
            environment.set("path", path)
            environment.set("scale", xml_scene.number(max(strength, 1e-9)))
            _rotation(environment, feeder, where, report)
            return
    report.warn(
        f"{where}: background colour from '{feeder.name}' ({feeder.bl_label}) "
        f"is not supported; grey used"
    )
    _constant(environment, (0.05 * strength,) * 3)


def _constant(environment: ET.Element, rgb: tuple[float, ...]) -> None:
    if max(rgb) <= 0:
        environment.set("type", "black")
        return
    environment.set("type", "constant")
    xml_scene.color(environment, "color", rgb)


def _rotation(
    environment: ET.Element, node: bpy.types.Node, where: str, report: ExportReport
) -> None:
    source = linked_output(node.inputs["Vector"])
    if source is None:
        return
    mapping = source.node
    if mapping.bl_idname != "ShaderNodeMapping" or mapping.vector_type not in ("POINT", "VECTOR"):
        report.warn(
            f"{where}: environment coordinates from '{mapping.name}' are not supported; ignored"
        )
        return
    rotation = constant(mapping.inputs["Rotation"])
    for axis, angle in zip("xyz", rotation, strict=True):  # type: ignore[call-overload]
        if abs(angle) > 1e-9:
            ET.SubElement(
                environment, "rotate", axis=axis, angle=xml_scene.number(-math.degrees(angle))
            )

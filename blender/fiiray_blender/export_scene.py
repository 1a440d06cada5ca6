"""Export a Blender scene (its evaluated depsgraph) as a fiiRay scene folder.

Geometry is written once per evaluated mesh: linked duplicates, collection instances and
geometry-node instances share one mesh file and become objects placing it (fiiRay's two-level
BVH), so 10,000 instances cost 10,000 short <obj> elements, not 10,000 copies."""

from __future__ import annotations

import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import bpy

from . import xml_scene
from .export_camera import export_camera, export_render_settings
from .export_lights import export_area_light, export_lamp, export_sphere_light
from .export_materials import MaterialExporter
from .export_mesh import MeshPart, export_mesh
from .export_textures import TextureExporter, safe_name
from .export_world import export_world
from .report import ExportReport
from .unique_names import UniqueNames
from .xml_scene import SceneDocument

SCENE_FILE = "scene.xml"


@dataclass
class ExportResult:
    scene_file: Path
    report: ExportReport
    meshes: int = 0
    objects: int = 0
    triangles: int = 0
    seconds: float = 0.0
    stats: dict[str, int] = field(default_factory=dict)


def export_scene(
    folder: Path,
    depsgraph: bpy.types.Depsgraph | None = None,
    spp: int | None = None,
) -> ExportResult:
    """Write folder/scene.xml with its meshes and textures; raises nothing for content the
    exporter cannot represent (see the result's report) but stops at a missing camera."""
    start = time.perf_counter()
    depsgraph = depsgraph or bpy.context.evaluated_depsgraph_get()
    scene = depsgraph.scene_eval
    folder.mkdir(parents=True, exist_ok=True)
    report = ExportReport()
    document = SceneDocument()
    textures = TextureExporter(document, folder, report)
    materials = MaterialExporter(document, textures, report)
    result = ExportResult(folder / SCENE_FILE, report)

    export_render_settings(document, scene, spp)
    export_camera(document, scene, depsgraph, report)
    export_world(document, scene, textures, report)

    names = UniqueNames("#")
    mesh_parts: dict[int, list[MeshPart]] = {}
    lamps = 0
    for instance in depsgraph.object_instances:
        obj = instance.object
        # Objects hidden from renders, and instancers that only place their instances.
        if obj.original.hide_render or not instance.show_self:
            continue
        if obj.type == "LIGHT":
            name = names(obj.name)
            matrix = instance.matrix_world.copy()
            if obj.data.type == "AREA":
                export_area_light(document, folder, obj, name, matrix, report)
            elif obj.data.type == "POINT" and obj.data.shadow_soft_size > 0:
                export_sphere_light(document, folder, obj, name, matrix, report)
            else:
                export_lamp(document, obj, name, matrix, report)
            lamps += 1
            continue
        if obj.type != "MESH" and not (
            obj.type in ("CURVE", "SURFACE", "FONT", "META") and obj.data is not None
        ):
            continue
        if not obj.visible_camera and not obj.visible_diffuse:
            continue
        mesh = obj.data if obj.type == "MESH" else None
        owned = None
        if mesh is None:
            owned = obj.to_mesh()
            mesh = owned
        key = mesh.as_pointer()
        if key not in mesh_parts or owned is not None:
            original = obj.original
            base = safe_name(
                original.data.name if original.type == "MESH" and owned is None else obj.name
            )
            parts = export_mesh(mesh, folder, names(f"mesh.{base}"))
            if owned is None:
                mesh_parts[key] = parts
            for part in parts:
                document.meshes.append(ET.Element("mesh", name=part.name, path=part.path))
                result.triangles += part.triangles
            result.meshes += len(parts)
        else:
            parts = mesh_parts[key]
        slots = obj.material_slots
        prims = [
            (
                part.name,
                materials.material(slots[part.slot].material if part.slot < len(slots) else None),
            )
            for part in parts
        ]
        if owned is not None:
            obj.to_mesh_clear()
        if not prims:
            continue
        placed = ET.SubElement(
            document.objects,
            "obj",
            name=names(
                obj.name if not instance.is_instance else f"{instance.parent.name}/{obj.name}"
            ),
        )
        xml_scene.matrix(placed, instance.matrix_world)
        for mesh_name, material in prims:
            ET.SubElement(placed, "prim", name=mesh_name, material=material)
        result.objects += 1

    if (
        lamps == 0
        and not materials.emissive
        and document.section("environment").get("type") == "black"
    ):
        report.warn(
            "the scene has no lights, no emissive material and a black world: it renders black"
        )
    if not report.errors:
        document.write(result.scene_file)
    result.seconds = time.perf_counter() - start
    return result

"""An evaluated Blender mesh as fiiRay mesh files: one .bmsh per material slot in use.

Blender stores normals and uvs per face corner; fiiRay per vertex. Corners are merged into one
vertex where position, normal, uv and colour all agree, so smooth surfaces share vertices, while
flat faces, sharp edges, custom split normals, uv seams and colour seams keep their own. The
render colour attribute (point or corner domain, read in scene-linear) is clamped to [0, 1],
fiiRay's range for colours that are reflectances."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import bpy
import numpy as np

from .bmsh import write_bmsh


@dataclass
class MeshPart:
    """One exported mesh file: the triangles of one material slot."""

    name: str
    path: str  # relative to the scene folder
    slot: int  # material index in the Blender mesh
    triangles: int


def _corner_colors(mesh: bpy.types.Mesh, corner_vertex: np.ndarray) -> np.ndarray | None:
    index = mesh.color_attributes.render_color_index
    if index < 0:
        return None
    attribute = mesh.color_attributes[index]
    rgba = np.empty(len(attribute.data) * 4, np.float32)
    attribute.data.foreach_get("color", rgba)  # scene-linear for byte and float colours alike
    rgb = np.clip(rgba.reshape(-1, 4)[:, :3], 0.0, 1.0)
    return rgb[corner_vertex] if attribute.domain == "POINT" else rgb


def _corner_arrays(mesh: bpy.types.Mesh) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    loops = len(mesh.loops)
    corner_vertex = np.empty(loops, np.int32)
    mesh.loops.foreach_get("vertex_index", corner_vertex)
    normals = np.empty(loops * 3, np.float32)
    mesh.corner_normals.foreach_get("vector", normals)
    uv_layer = next((layer for layer in mesh.uv_layers if layer.active_render), None)
    uvs = None
    if uv_layer is not None:
        uvs = np.empty(loops * 2, np.float32)
        uv_layer.uv.foreach_get("vector", uvs)
        uvs = uvs.reshape(-1, 2)
    return corner_vertex, normals.reshape(-1, 3), uvs


def export_mesh(mesh: bpy.types.Mesh, folder: Path, base_name: str) -> list[MeshPart]:
    """Write `mesh` (already evaluated) under folder/meshes; names start with base_name."""
    mesh.calc_loop_triangles()
    count = len(mesh.loop_triangles)
    if count == 0:
        return []
    tri_corners = np.empty(count * 3, np.int32)
    mesh.loop_triangles.foreach_get("loops", tri_corners)
    tri_face = np.empty(count, np.int32)
    mesh.loop_triangles.foreach_get("polygon_index", tri_face)
    face_slot = np.empty(len(mesh.polygons), np.int32)
    mesh.polygons.foreach_get("material_index", face_slot)
    tri_slot = face_slot[tri_face]
    positions = np.empty(len(mesh.vertices) * 3, np.float32)
    mesh.vertices.foreach_get("co", positions)
    positions = positions.reshape(-1, 3)

    corner_vertex, corner_normal, corner_uv = _corner_arrays(mesh)
    corner_color = _corner_colors(mesh, corner_vertex)
    # One record per corner; equal records become one vertex.
    fields = [("v", "<i4"), ("n", "<f4", 3)] + ([("uv", "<f4", 2)] if corner_uv is not None else [])
    fields += [("rgb", "<f4", 3)] if corner_color is not None else []
    record = np.empty(len(corner_vertex), dtype=fields)
    record["v"], record["n"] = corner_vertex, corner_normal
    if corner_uv is not None:
        record["uv"] = corner_uv
    if corner_color is not None:
        record["rgb"] = corner_color
    unique, corner_to_vertex = np.unique(record.view(np.void(record.itemsize)), return_inverse=True)
    unique = unique.view(record.dtype).reshape(-1)
    triangles = corner_to_vertex.reshape(-1)[tri_corners].reshape(-1, 3)

    (folder / "meshes").mkdir(parents=True, exist_ok=True)
    parts = []
    slots = np.unique(tri_slot)
    for slot in slots:
        tris = triangles if len(slots) == 1 else triangles[tri_slot == slot]
        used, local = np.unique(tris, return_inverse=True)
        vertices = unique[used]
        name = base_name if len(slots) == 1 else f"{base_name}.{int(slot)}"
        path = f"meshes/{name}.bmsh"
        write_bmsh(
            folder / path,
            positions[vertices["v"]],
            local.reshape(-1, 3).astype(np.uint32),
            vertices["n"],
            vertices["uv"] if corner_uv is not None else None,
            vertices["rgb"] if corner_color is not None else None,
        )
        parts.append(MeshPart(name, path, int(slot), len(tris)))
    return parts

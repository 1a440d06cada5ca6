"""Mitsuba shapes -> fiiRay meshes and instances.

- ``obj``, ``ply``, ``serialized``: the file's mesh (read once however many shapes use it).
  Texture coordinates become fiiRay's ((0, 0) at the image's bottom-left): Mitsuba flips an OBJ
  file's v on reading (``flip_tex_coords``, default true) and its bitmaps put v = 0 at the top,
  so OBJ uvs are used as written, and PLY and serialized uvs (kept as stored by Mitsuba) as
  (u, 1 - v). A mesh without normals gets Mitsuba's smooth vertex normals (the faces' normals
  weighted by the corner angles, Thuermer & Wuethrich 1998) unless ``face_normals`` is true.
- ``rectangle``, ``cube``, ``sphere`` (``center``, ``radius``), ``cylinder`` (``p0``, ``p1``,
  ``radius``), ``disk``: tessellated (see :mod:`fiiray.mitsuba.tessellation`).
- ``flip_normals`` reverses the triangles' winding and the normals; ``to_world`` is the
  instance's transform.
- ``shapegroup`` + ``instance``: the group's shapes, each placed by the instance's transform
  times its own; their meshes are stored once.
- A shape's ``bsdf`` (nested or ``<ref>``) is its material; an ``area`` emitter nested in it
  makes it an emitter (its diffuse bsdf's reflectance under the emission).
"""

from __future__ import annotations

import dataclasses
import os
from typing import TYPE_CHECKING

import numpy as np

from fiiray.errors import did_you_mean
from fiiray.meshio import MeshData, read_obj, read_ply
from fiiray.meshio.serialized import read_serialized
from fiiray.mitsuba import tessellation
from fiiray.mitsuba.plugin import Plugin
from fiiray.mitsuba.xml_reader import Node
from fiiray.scene_loader import InstanceSpec, MeshSpec

if TYPE_CHECKING:
    from fiiray.mitsuba.importer import MitsubaImporter

__all__ = ["SHAPE_TYPES", "import_shape", "vertex_normals"]

_FILE_SHAPES = ("obj", "ply", "serialized")
_ANALYTIC = ("rectangle", "cube", "sphere", "cylinder", "disk")
SHAPE_TYPES = (*_FILE_SHAPES, *_ANALYTIC, "shapegroup", "instance")
_UNSUPPORTED = {
    "bsplinecurve": "curves are not supported by fiiRay",
    "linearcurve": "curves are not supported by fiiRay",
    "sdfgrid": "SDF grids are not supported by fiiRay",
    "ellipsoids": "ellipsoids are not supported by fiiRay",
    "ellipsoidsmesh": "ellipsoids are not supported by fiiRay",
    "merge": "the merge shape is not supported; list its shapes directly",
}


def vertex_normals(positions: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """Smooth vertex normals: each face's unit normal weighted by its angle at the vertex."""
    p = positions.astype(np.float64)
    normals = np.zeros_like(p)
    corners = [p[indices[:, k]] for k in range(3)]
    face = np.cross(corners[1] - corners[0], corners[2] - corners[0])
    length = np.linalg.norm(face, axis=1, keepdims=True)
    face = np.divide(face, length, out=np.zeros_like(face), where=length > 0)
    for k in range(3):
        e1 = corners[(k + 1) % 3] - corners[k]
        e2 = corners[(k + 2) % 3] - corners[k]
        n1 = np.linalg.norm(e1, axis=1)
        n2 = np.linalg.norm(e2, axis=1)
        cos = np.einsum("ij,ij->i", e1, e2) / np.maximum(n1 * n2, 1e-300)
        angle = np.arccos(np.clip(cos, -1.0, 1.0))
        weighted = face * angle[:, None]
        for axis in range(3):  # bincount sums per vertex far faster than np.add.at
            normals[:, axis] += np.bincount(indices[:, k], weighted[:, axis], minlength=len(p))
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    fallback = np.tile([0.0, 0.0, 1.0], (len(p), 1))
    return np.where(length > 0, normals / np.maximum(length, 1e-300), fallback)


def _is_closed(mesh: MeshData) -> bool:
    """Whether every edge (vertices welded by position) is shared by exactly two triangles."""
    scale = float(np.abs(mesh.positions).max(initial=0.0)) or 1.0
    # Positions snapped to 2^-19 of the mesh's extent, packed 21 bits a coordinate into one
    # integer key: one-dimensional uniques sort far faster than rows do.
    snapped = np.rint(mesh.positions.astype(np.float64) * (2**19 / scale)).astype(np.int64) + 2**19
    keys = (snapped[:, 0] << 42) | (snapped[:, 1] << 21) | snapped[:, 2]
    _, weld = np.unique(keys, return_inverse=True)
    tri = weld.reshape(-1)[mesh.indices]
    tri = tri[(tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 0] != tri[:, 2])]
    edges = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    if edges.size == 0:
        return False
    _, counts = np.unique(edges[:, 0] * (int(weld.max()) + 1) + edges[:, 1], return_counts=True)
    return bool((counts == 2).all())


def _flipped(mesh: MeshData) -> MeshData:
    normals = None if mesh.normals is None else -mesh.normals
    return dataclasses.replace(
        mesh, indices=np.ascontiguousarray(mesh.indices[:, ::-1]), normals=normals
    )


def _flip_v(mesh: MeshData) -> MeshData:
    if mesh.uvs is None:
        return mesh
    uvs = mesh.uvs.copy()
    uvs[:, 1] = 1.0 - uvs[:, 1]
    return dataclasses.replace(mesh, uvs=uvs)


def _file_mesh(imp: MitsubaImporter, plugin: Plugin) -> tuple[MeshData, tuple[object, ...]]:
    candidate, resolved, _ = imp.plugin_file(plugin, "mesh file")
    face_normals = plugin.boolean("face_normals", False)
    flip_normals = plugin.boolean("flip_normals", False)
    flip_uv = plugin.boolean("flip_tex_coords", True) if plugin.type == "obj" else True
    index = plugin.integer("shape_index", 0) if plugin.type == "serialized" else 0
    key = ("file", os.fspath(resolved), index, face_normals, flip_normals, flip_uv)
    cached = imp.mesh_cache.get(key)
    if cached is not None:
        return imp.meshes[cached].mesh, key
    if plugin.type == "obj":
        mesh = read_obj(candidate)
        if not flip_uv:
            mesh = _flip_v(mesh)
    elif plugin.type == "ply":
        mesh = _flip_v(read_ply(candidate))
    else:
        serialized = read_serialized(candidate, index)
        mesh = _flip_v(dataclasses.replace(serialized.mesh, colors=serialized.colors))
        face_normals = face_normals or serialized.face_normals
    if face_normals:
        mesh = dataclasses.replace(mesh, normals=None)
    elif mesh.normals is None and mesh.triangle_count:
        mesh = dataclasses.replace(mesh, normals=vertex_normals(mesh.positions, mesh.indices))
    if flip_normals:
        mesh = _flipped(mesh)
    return mesh, key


def _analytic_mesh(plugin: Plugin) -> tuple[MeshData, tuple[object, ...], np.ndarray]:
    """The shape's mesh in its own space and the transform placing it in the shape's space."""
    local = np.eye(4)
    if plugin.type == "sphere":
        center = np.array(plugin.point("center", (0.0, 0.0, 0.0)))
        radius = plugin.float("radius", 1.0)
        if not radius > 0:
            raise (plugin.property_node("radius") or plugin.node).error("radius must be > 0")
        local[:3, :3] *= radius
        local[:3, 3] = center
        mesh = tessellation.sphere()
    elif plugin.type == "cylinder":
        p0 = np.array(plugin.point("p0", (0.0, 0.0, 0.0)))
        p1 = np.array(plugin.point("p1", (0.0, 0.0, 1.0)))
        radius = plugin.float("radius", 1.0)
        axis = p1 - p0
        if not (np.linalg.norm(axis) > 0 and radius > 0):
            raise plugin.node.error("a cylinder needs p0 != p1 and radius > 0")
        z = axis / np.linalg.norm(axis)
        helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        x = np.cross(helper, z)
        x /= np.linalg.norm(x)
        y = np.cross(z, x)
        local[:3, 0], local[:3, 1] = x * radius, y * radius
        local[:3, 2], local[:3, 3] = axis, p0
        mesh = tessellation.cylinder()
    else:
        mesh = {
            "rectangle": tessellation.rectangle,
            "cube": tessellation.cube,
            "disk": tessellation.disk,
        }[plugin.type]()
    flip_normals = plugin.boolean("flip_normals", False)
    if flip_normals:
        mesh = _flipped(mesh)
    return mesh, ("analytic", plugin.type, flip_normals), local


def _material(imp: MitsubaImporter, plugin: Plugin) -> tuple[str, bool]:
    """(material name, whether its BSDF is one-sided in Mitsuba) of a shape."""
    from fiiray.mitsuba import bsdfs, emitters

    node = plugin.node
    bsdf_nodes = plugin.nested("bsdf")
    if len(bsdf_nodes) > 1:
        raise bsdf_nodes[1].error("a shape takes one bsdf; remove the others")
    emitter_nodes = plugin.nested("emitter")
    if len(emitter_nodes) > 1:
        raise emitter_nodes[1].error("a shape takes one emitter; remove the others")
    for tag in ("medium", "sensor", "texture", "shape"):
        for other in plugin.nested(tag):
            if tag == "medium":
                raise other.error("participating media are not supported by fiiRay")
            raise other.error(f"a <{tag}> cannot be nested in a shape here")
    bsdf_node = bsdf_nodes[0] if bsdf_nodes else None
    if emitter_nodes:
        return emitters.area_material(imp, emitter_nodes[0], bsdf_node, node), False
    if bsdf_node is None:
        return bsdfs.default_material(imp), True
    return bsdfs.import_bsdf(imp, bsdf_node), bsdfs.is_one_sided(imp, bsdf_node)


def _shape_meshes(imp: MitsubaImporter, node: Node) -> list[tuple[str, str, np.ndarray, Node]]:
    """(mesh name, material name, transform, node) of each mesh a shape places."""
    plugin = Plugin(node, imp.resolve)
    kind = plugin.type
    if kind in _UNSUPPORTED:
        raise node.error(f"the Mitsuba shape '{kind}': {_UNSUPPORTED[kind]}")
    if kind not in SHAPE_TYPES:
        hint = did_you_mean(kind, SHAPE_TYPES)
        raise node.error(
            f"unknown shape type '{kind}'; {hint}fiiRay imports: {', '.join(SHAPE_TYPES)}"
        )
    if kind == "instance":
        return _instance(imp, plugin)
    if kind == "shapegroup":
        raise node.error('a shapegroup is placed by <shape type="instance"> elements only')
    to_world = plugin.transform("to_world")
    local = np.eye(4)
    if kind in _FILE_SHAPES:
        mesh, key = _file_mesh(imp, plugin)
    else:
        mesh, key, local = _analytic_mesh(plugin)
    material, one_sided = _material(imp, plugin)
    plugin.finish(_reads(kind))
    name = imp.mesh_cache.get(key)
    if name is None:
        name = imp.unique_name(node, f"{kind}-{node.line}") if kind in _FILE_SHAPES else kind
        if name in imp.meshes:
            name = imp.unique_name(node, f"{kind}-{node.line}")
        imp._names.add(name)
        mesh = dataclasses.replace(mesh, name=name)
        imp.meshes[name] = MeshSpec(mesh, imp.origin(node), (str(key), 0), material)
        imp.mesh_cache[key] = name
    transform = to_world @ local
    if not np.isfinite(transform).all() or abs(np.linalg.det(transform[:3, :3])) < 1e-300:
        raise node.error("the shape's to_world is singular (a zero scale?) or not finite")
    if one_sided and not _is_closed(imp.meshes[name].mesh):
        imp.warn(
            node,
            "Mitsuba's bsdfs are one-sided (black seen from the back) unless wrapped in "
            "'twosided'; fiiRay's opaque materials reflect on both sides, so where the back of "
            "this open surface is seen the two renderers differ: wrap the bsdf in twosided if "
            "both sides should reflect",
        )
    return [(name, material, transform, node)]


def _reads(kind: str) -> tuple[str, ...]:
    common = ("to_world", "flip_normals", "bsdf", "emitter")
    return {
        "obj": (*common, "filename", "face_normals", "flip_tex_coords"),
        "ply": (*common, "filename", "face_normals"),
        "serialized": (*common, "filename", "face_normals", "shape_index"),
        "sphere": (*common, "center", "radius"),
        "cylinder": (*common, "p0", "p1", "radius"),
    }.get(kind, common)


def _instance(imp: MitsubaImporter, plugin: Plugin) -> list[tuple[str, str, np.ndarray, Node]]:
    groups = [child for child in plugin.nested("shape") if child.attrib.get("type") == "shapegroup"]
    if len(groups) != 1 or len(plugin.nested("shape")) != 1:
        raise plugin.node.error(
            'an instance needs exactly one <ref id="..."/> to a shape of type "shapegroup"'
        )
    group = groups[0]
    to_world = plugin.transform("to_world")
    plugin.finish(("to_world",))
    members = imp.groups.get(id(group))
    if members is None:
        members = []
        group_plugin = Plugin(group, imp.resolve)
        group_plugin.finish(())
        for child in group_plugin.nested("shape"):
            if child.attrib.get("type") in ("instance", "shapegroup"):
                raise child.error("a shapegroup cannot hold instances or other shapegroups")
            for mesh, material, transform, _ in _shape_meshes(imp, child):
                members.append((mesh, material, transform))
        if not members:
            raise group.error("the shapegroup holds no shapes")
        imp.groups[id(group)] = members
    return [
        (mesh, material, to_world @ transform, plugin.node) for mesh, material, transform in members
    ]


def import_shape(imp: MitsubaImporter, node: Node) -> None:
    for mesh, material, transform, where in _shape_meshes(imp, node):
        imp.instances.append(InstanceSpec(mesh, material, transform, imp.origin(where)))

"""The .msh XML mesh file: several named meshes in one readable file.

    <meshes version="1">
      <mesh name="floor" material="white">
        <positions count="4">x y z  x y z ...</positions>
        <normals>nx ny nz ...</normals>      optional, one per vertex
        <uvs>u v ...</uvs>                   optional, one per vertex
        <triangles count="2">i j k ...</triangles>
      </mesh>
    </meshes>

Numbers are whitespace separated; indices count from 0; counter-clockwise triangles face
front. ``count`` attributes are optional and checked when present. docs/scene-format.md is the
reference.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from io import StringIO
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from fiiray.errors import SceneError
from fiiray.meshio.mesh_data import MeshData, check_mesh, index_problem
from fiiray.meshio.numbers import NumberTextError, format_rows, parse_floats, parse_indices
from fiiray.safe_xml import XmlElement, parse_xml_file

__all__ = ["MSH_VERSION", "read_msh", "read_msh_located", "write_msh"]

MSH_VERSION = "1"
_ARRAYS = {"positions": 3, "normals": 3, "uvs": 2, "triangles": 3}


def read_msh(path: str | os.PathLike[str]) -> list[MeshData]:
    """Every mesh of a .msh file, in file order."""
    return [mesh for mesh, _ in read_msh_located(path)]


def read_msh_located(path: str | os.PathLike[str]) -> list[tuple[MeshData, str]]:
    """Every mesh of a .msh file with its location (``line 3, <mesh name="floor">``), so
    later messages about a mesh can point at its element."""
    root = parse_xml_file(path)
    if root.tag != "meshes":
        raise SceneError(
            f"the root element is <{root.tag}>; a .msh file starts with "
            f'<meshes version="{MSH_VERSION}">',
            file=path,
            location=root.where(),
        )
    _only(path, root, attributes={"version"}, children={"mesh"})
    version = root.attrib.get("version", MSH_VERSION)
    if version != MSH_VERSION:
        raise SceneError(
            f"unsupported .msh version {version!r}; this fiiRay reads version {MSH_VERSION}",
            file=path,
            location=root.where(),
        )
    meshes: list[tuple[MeshData, str]] = []
    seen: dict[str, XmlElement] = {}
    for element in root.children:
        mesh = _read_mesh(path, element)
        if mesh.name in seen:
            raise SceneError(
                f"mesh name '{mesh.name}' is already used on line {seen[mesh.name].line}; "
                "give each mesh a unique name",
                file=path,
                location=element.where(),
            )
        seen[mesh.name] = element
        meshes.append((mesh, element.where()))
    return meshes


def _read_mesh(path: str | os.PathLike[str], element: XmlElement) -> MeshData:
    _only(path, element, attributes={"name", "material"}, children=set(_ARRAYS))
    if not element.attrib.get("name"):
        raise SceneError(
            'the mesh has no name; add name="..." (scenes refer to meshes by name)',
            file=path,
            location=element.where(),
        )
    arrays: dict[str, np.ndarray] = {}
    for child in element.children:
        if child.tag in arrays:
            raise SceneError(
                f"<{child.tag}> is given twice in this mesh; keep one",
                file=path,
                location=child.where(),
            )
        arrays[child.tag] = _read_array(path, child)
    for required in ("positions", "triangles"):
        if required not in arrays:
            raise SceneError(
                f"the mesh has no <{required}>; add it", file=path, location=element.where()
            )
    vertex_count = arrays["positions"].shape[0]
    for optional in ("normals", "uvs"):
        if optional in arrays and arrays[optional].shape[0] != vertex_count:
            child = element.child(optional)
            assert child is not None
            raise SceneError(
                f"<{optional}> has {arrays[optional].shape[0]} entries but <positions> has "
                f"{vertex_count}; give one per vertex",
                file=path,
                location=child.where(),
            )
    triangles_element = element.child("triangles")
    assert triangles_element is not None
    problem = index_problem(arrays["triangles"], vertex_count)
    if problem:
        raise SceneError(problem, file=path, location=triangles_element.where())
    mesh = MeshData(
        positions=arrays["positions"],
        indices=arrays["triangles"],
        normals=arrays.get("normals"),
        uvs=arrays.get("uvs"),
        name=element.attrib["name"],
        material=element.attrib.get("material"),
    )
    check_mesh(mesh, path, element.where())
    return mesh


def _read_array(path: str | os.PathLike[str], element: XmlElement) -> np.ndarray:
    _only(path, element, attributes={"count"}, children=set(), text=True)
    width = _ARRAYS[element.tag]
    try:
        values = (
            parse_indices(element.text)
            if element.tag == "triangles"
            else parse_floats(element.text)
        )
    except NumberTextError as error:
        raise SceneError(
            f"{error}; write plain numbers separated by spaces",
            file=path,
            location=element.where(),
        ) from None
    if values.size % width:
        raise SceneError(
            f"{values.size} numbers is not a multiple of {width} ({width} per entry); "
            "a number is missing or extra",
            file=path,
            location=element.where(),
        )
    rows = values.size // width
    if "count" in element.attrib:
        try:
            count = int(element.attrib["count"])
        except ValueError:
            count = -1
        if count != rows:
            raise SceneError(
                f'count="{element.attrib["count"]}" but {rows} entries are given; '
                "fix the count or the data",
                file=path,
                location=element.where(),
            )
    if element.tag == "triangles":
        return values.reshape(rows, width)
    return values.astype(np.float32).reshape(rows, width)


def _only(
    path: str | os.PathLike[str],
    element: XmlElement,
    *,
    attributes: set[str],
    children: set[str],
    text: bool = False,
) -> None:
    """Refuse unknown attributes, unknown child elements and stray text: typos must not pass."""
    for name in element.attrib:
        if name not in attributes:
            allowed = ", ".join(sorted(attributes)) or "none"
            raise SceneError(
                f"unknown attribute '{name}' on <{element.tag}>; allowed: {allowed}",
                file=path,
                location=element.where(),
            )
    for child in element.children:
        if child.tag not in children:
            allowed = ", ".join(f"<{c}>" for c in sorted(children)) or "no child elements"
            raise SceneError(
                f"unknown element <{child.tag}> in <{element.tag}>; allowed: {allowed}",
                file=path,
                location=child.where(),
            )
    if not text and element.text.strip():
        raise SceneError(
            f"unexpected text {element.text.strip()[:40]!r} in <{element.tag}>",
            file=path,
            location=element.where(),
        )


def write_msh(path: str | os.PathLike[str], meshes: Iterable[MeshData]) -> None:
    """Write meshes as a .msh file (values read back bit for bit)."""
    out = StringIO()
    out.write(f'<?xml version="1.0" encoding="utf-8"?>\n<meshes version="{MSH_VERSION}">\n')
    for mesh in meshes:
        material = f" material={quoteattr(mesh.material)}" if mesh.material else ""
        out.write(f"  <mesh name={quoteattr(mesh.name)}{material}>\n")
        for tag, array in (
            ("positions", mesh.positions),
            ("normals", mesh.normals),
            ("uvs", mesh.uvs),
            ("triangles", mesh.indices),
        ):
            if array is not None:
                out.write(f'    <{tag} count="{array.shape[0]}">\n')
                out.write(format_rows(array, "      "))
                out.write(f"    </{tag}>\n")
        out.write("  </mesh>\n")
    out.write("</meshes>\n")
    Path(path).write_text(out.getvalue(), encoding="utf-8")

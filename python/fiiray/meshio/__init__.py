"""Mesh files: one reader (and writer) per format, all producing :class:`MeshData`.

Formats by extension (case-insensitive): ``.msh`` (fiiRay XML, several named meshes),
``.bmsh`` (fiiRay binary, one mesh), ``.ply`` (ASCII or binary) and ``.obj``. Readers raise
:class:`fiiray.errors.SceneError` naming the file and the place in it.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from fiiray.errors import SceneError
from fiiray.meshio.bmsh import read_bmsh, write_bmsh
from fiiray.meshio.mesh_data import MeshData, check_mesh
from fiiray.meshio.msh import read_msh, write_msh
from fiiray.meshio.obj import read_obj, write_obj
from fiiray.meshio.ply import read_ply, write_ply

__all__ = [
    "MESH_EXTENSIONS",
    "MeshData",
    "check_mesh",
    "read_bmsh",
    "read_mesh",
    "read_meshes",
    "read_msh",
    "read_obj",
    "read_ply",
    "write_bmsh",
    "write_msh",
    "write_obj",
    "write_ply",
]

_READERS: dict[str, Callable[[str | os.PathLike[str]], list[MeshData]]] = {
    ".msh": read_msh,
    ".bmsh": lambda path: [read_bmsh(path)],
    ".ply": lambda path: [read_ply(path)],
    ".obj": lambda path: [read_obj(path)],
}
MESH_EXTENSIONS = tuple(_READERS)


def read_meshes(path: str | os.PathLike[str]) -> list[MeshData]:
    """Every mesh in the file (only .msh files hold more than one)."""
    extension = Path(path).suffix.lower()
    reader = _READERS.get(extension)
    if reader is None:
        raise SceneError(
            f"unknown mesh file extension '{extension}'; use one of: {', '.join(MESH_EXTENSIONS)}",
            file=path,
        )
    return reader(path)


def read_mesh(path: str | os.PathLike[str], name: str | None = None) -> MeshData:
    """The one mesh of a file, or the mesh called ``name`` (needed for a multi-mesh .msh)."""
    meshes = read_meshes(path)
    if name is not None:
        for mesh in meshes:
            if mesh.name == name:
                return mesh
        names = ", ".join(mesh.name for mesh in meshes)
        raise SceneError(f"no mesh named '{name}'; the file has: {names}", file=path)
    if len(meshes) != 1:
        raise SceneError(
            f"the file holds {len(meshes)} meshes; pass the name of one "
            f"({', '.join(mesh.name for mesh in meshes)})",
            file=path,
        )
    return meshes[0]

"""Wavefront OBJ meshes: read by the native parser in one pass over the file's bytes
(native/include/fiiray/obj_parser.h says what it reads and how corners become vertices), the
file becoming one mesh; written with shared v/vt/vn numbers."""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np

from fiiray import _native
from fiiray.errors import SceneError
from fiiray.meshio.mesh_data import MeshData, check_mesh
from fiiray.meshio.numbers import format_rows

__all__ = ["read_obj", "write_obj"]


def read_obj(path: str | os.PathLike[str]) -> MeshData:
    """Read an OBJ file as one mesh named after the file (without extension)."""
    try:
        raw = Path(path).read_bytes()
    except OSError as error:
        raise SceneError(
            f"cannot read the file ({error.strerror or error}); check the path and permissions",
            file=path,
        ) from error
    parsed = _native.parse_obj(raw)
    if "error" in parsed:
        message = re.sub(
            r"\{(token|part)\}",
            lambda field: repr(parsed[field[1]].decode(errors="replace")),
            parsed["error"],
        )
        raise SceneError(message, file=path, location=f"line {parsed['line']}")
    mesh = MeshData(
        parsed["positions"],
        parsed["indices"],
        normals=parsed["normals"],
        uvs=parsed["uvs"],
        name=Path(path).stem,
    )
    check_mesh(mesh, path, None)
    return mesh


def write_obj(path: str | os.PathLike[str], mesh: MeshData) -> None:
    """Write ``mesh`` as OBJ: v, vt, vn and triangles whose corners share one index (i/i/i)."""
    parts = [f"# {mesh.name or 'mesh'}, written by fiiray\n"]
    for keyword, array in (("v", mesh.positions), ("vt", mesh.uvs), ("vn", mesh.normals)):
        if array is not None:
            parts.append(format_rows(array, f"{keyword} "))
    index = (mesh.indices.astype(np.int64) + 1).astype(str)
    fields, separator = {
        (True, True): (3, "/"),
        (True, False): (2, "/"),
        (False, True): (2, "//"),
        (False, False): (1, ""),
    }[(mesh.uvs is not None, mesh.normals is not None)]
    corner = index
    for _ in range(fields - 1):
        corner = np.char.add(np.char.add(corner, separator), index)
    parts.append(format_rows(corner, "f "))
    Path(path).write_text("".join(parts), encoding="utf-8")

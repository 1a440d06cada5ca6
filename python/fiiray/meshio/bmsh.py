"""The .bmsh binary mesh file: one mesh, loaded straight into numpy arrays.

Layout, version 1, all little-endian (docs/scene-format.md has the byte table):

    offset  size   field
    0       8      magic b"FIIBMSH\\0"
    8       4      uint32 version = 1
    12      4      uint32 flags: bit 0 normals, bit 1 uvs, bit 2 colours present; others 0
    16      8      uint64 vertex_count N
    24      8      uint64 triangle_count M
    32      12N    float32 positions, x y z per vertex
    ...     12N    float32 normals (if bit 0)
    ...     8N     float32 uvs (if bit 1)
    ...     12N    float32 vertex colours, linear RGB in [0, 1] (if bit 2)
    ...     12M    uint32 indices, 3 per triangle, counter-clockwise = front

The file size must match the header exactly, which catches truncation and trailing garbage.
Every array starts at a multiple of 4 bytes, so numpy views need no realignment.
"""

from __future__ import annotations

import os
import struct
from pathlib import Path

import numpy as np

from fiiray.errors import SceneError
from fiiray.meshio.mesh_data import MeshData, check_mesh

__all__ = ["FLAG_COLORS", "FLAG_NORMALS", "FLAG_UVS", "MAGIC", "VERSION", "read_bmsh", "write_bmsh"]

MAGIC = b"FIIBMSH\0"
VERSION = 1
FLAG_NORMALS = 1
FLAG_UVS = 2
FLAG_COLORS = 4
_KNOWN_FLAGS = FLAG_NORMALS | FLAG_UVS | FLAG_COLORS
_HEADER = struct.Struct("<8sIIQQ")  # 32 bytes


def _layout(flags: int, vertices: int, triangles: int) -> list[tuple[str, str, int, int]]:
    """(name, dtype, width, rows) of each array in file order."""
    arrays = [("positions", "<f4", 3, vertices)]
    if flags & FLAG_NORMALS:
        arrays.append(("normals", "<f4", 3, vertices))
    if flags & FLAG_UVS:
        arrays.append(("uvs", "<f4", 2, vertices))
    if flags & FLAG_COLORS:
        arrays.append(("colors", "<f4", 3, vertices))
    arrays.append(("indices", "<u4", 3, triangles))
    return arrays


def read_bmsh(path: str | os.PathLike[str]) -> MeshData:
    """Read a .bmsh file; the mesh is named after the file (without extension)."""
    try:
        with open(path, "rb") as stream:
            size = os.fstat(stream.fileno()).st_size
            header = stream.read(_HEADER.size)
            if len(header) < _HEADER.size:
                raise SceneError(
                    f"the file is {size} bytes, shorter than the {_HEADER.size}-byte .bmsh "
                    "header; it is truncated or not a .bmsh file",
                    file=path,
                    location="header",
                )
            magic, version, flags, vertices, triangles = _HEADER.unpack(header)
            _check_header(path, size, magic, version, flags, vertices, triangles)
            # One read into a writable buffer; the arrays are views of it (no per-array copy).
            body = bytearray(size - _HEADER.size)
            stream.readinto(body)
    except OSError as error:
        raise SceneError(
            f"cannot read the file ({error.strerror or error}); check the path and permissions",
            file=path,
        ) from error

    arrays: dict[str, np.ndarray] = {}
    offset = 0
    for name, dtype, width, rows in _layout(flags, vertices, triangles):
        array = np.frombuffer(body, dtype=dtype, count=rows * width, offset=offset)
        arrays[name] = array.reshape(rows, width)
        offset += array.nbytes
    mesh = MeshData(
        positions=arrays["positions"].astype(np.float32, copy=False),
        indices=arrays["indices"].astype(np.uint32, copy=False),
        normals=arrays["normals"].astype(np.float32, copy=False) if "normals" in arrays else None,
        uvs=arrays["uvs"].astype(np.float32, copy=False) if "uvs" in arrays else None,
        name=Path(path).stem,
        colors=arrays["colors"].astype(np.float32, copy=False) if "colors" in arrays else None,
    )
    check_mesh(mesh, path, None)
    return mesh


def _check_header(
    path: str | os.PathLike[str],
    size: int,
    magic: bytes,
    version: int,
    flags: int,
    vertices: int,
    triangles: int,
) -> None:
    def fail(message: str) -> SceneError:
        return SceneError(message, file=path, location="header")

    if magic != MAGIC:
        raise fail(
            f"the file starts with {magic!r}, not the .bmsh magic {MAGIC!r}; it is not a "
            ".bmsh file (check the extension)"
        )
    if version != VERSION:
        raise fail(
            f".bmsh version {version} is not supported (this fiiRay reads version {VERSION}); "
            "re-export the mesh or update fiiRay"
        )
    if flags & ~_KNOWN_FLAGS:
        raise fail(
            f"flags 0x{flags:x} set unknown bits (only bit 0 = normals, bit 1 = uvs and bit 2 = "
            "colours exist); "
            "the file is damaged or needs a newer fiiRay"
        )
    if vertices >= 2**32:
        raise fail(f"vertex count {vertices} does not fit 32-bit indices; split the mesh")
    expected = _HEADER.size + sum(
        np.dtype(dtype).itemsize * width * rows
        for _, dtype, width, rows in _layout(flags, vertices, triangles)
    )
    if expected != size:
        raise fail(
            f"the header promises {vertices} vertices and {triangles} triangles "
            f"({expected} bytes) but the file has {size} bytes; it is truncated or damaged, "
            "re-export it"
        )


def write_bmsh(path: str | os.PathLike[str], mesh: MeshData) -> None:
    """Write ``mesh`` as .bmsh version 1 (name and material are not stored)."""
    flags = (
        (FLAG_NORMALS if mesh.normals is not None else 0)
        | (FLAG_UVS if mesh.uvs is not None else 0)
        | (FLAG_COLORS if mesh.colors is not None else 0)
    )
    with open(path, "wb") as stream:
        stream.write(_HEADER.pack(MAGIC, VERSION, flags, mesh.vertex_count, mesh.triangle_count))
        for array, dtype in (
            (mesh.positions, "<f4"),
            (mesh.normals, "<f4"),
            (mesh.uvs, "<f4"),
            (mesh.colors, "<f4"),
            (mesh.indices, "<u4"),
        ):
            if array is not None:
                stream.write(np.ascontiguousarray(array, dtype=dtype).tobytes())

"""Mitsuba's ``.serialized`` meshes: several zlib-compressed meshes in one file.

Written from the format Mitsuba's documentation gives (the ``serialized`` shape plugin):

- each mesh starts with the uint16 magic 0x041C and the uint16 format version (3 or 4),
  followed by a zlib stream holding: uint32 flags (0x0001 vertex normals, 0x0002 uvs,
  0x0008 vertex colours, 0x0010 face normals wanted, 0x1000 float32, 0x2000 float64);
  version 4 only: the mesh's name, UTF-8 ending in a zero byte; uint64 vertex count; uint64
  triangle count; then the positions (3 per vertex), the normals, uvs (2 per vertex) and
  colours if flagged, all float32 or float64; then the triangles' indices, uint32 (uint64 when
  there are more than 2^32 vertices);
- the file ends with a table: each mesh's byte offset (uint64 in version 4, uint32 in version
  3), then the uint32 mesh count.

All little-endian. Sizes are checked before anything is allocated: the counts a header claims
must fit in what the compressed stream could hold (deflate expands at most 1032-fold), so a
forged header cannot make the reader allocate more than a bounded multiple of the file.
"""

from __future__ import annotations

import os
import struct
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fiiray.errors import SceneError
from fiiray.meshio.mesh_data import MeshData, check_mesh, index_problem

__all__ = ["SerializedMesh", "read_serialized"]

MAGIC = 0x041C
_DEFLATE_MAX_RATIO = 1032
_HAS_NORMALS, _HAS_UVS, _HAS_COLORS, _FACE_NORMALS = 0x0001, 0x0002, 0x0008, 0x0010
_SINGLE, _DOUBLE = 0x1000, 0x2000
_KNOWN_FLAGS = _HAS_NORMALS | _HAS_UVS | _HAS_COLORS | _FACE_NORMALS | _SINGLE | _DOUBLE
_MAX_NAME = 4096


@dataclass
class SerializedMesh:
    """One mesh of the file: its data (uvs as stored, Mitsuba's v-down convention), name, the
    per-vertex colours if stored, and whether the file asks for face normals."""

    mesh: MeshData
    colors: np.ndarray | None
    face_normals: bool


def _error(path: str | os.PathLike[str], message: str, where: str | None = None) -> SceneError:
    return SceneError(message, file=path, location=where)


def mesh_count(path: str | os.PathLike[str], data: bytes) -> tuple[int, list[int]]:
    """(version, byte offset of each mesh) from the table at the end of the file."""
    if len(data) < 8:
        raise _error(path, "the file is too short to be a Mitsuba .serialized mesh")
    magic, version = struct.unpack_from("<HH", data, 0)
    if magic != MAGIC:
        raise _error(
            path,
            f"the file does not start with the .serialized magic 0x041C (found {magic:#06x}); "
            "it is not a Mitsuba serialized mesh",
            "bytes 0-1",
        )
    if version not in (3, 4):
        raise _error(path, f"format version {version}; this reader knows 3 and 4", "bytes 2-3")
    (count,) = struct.unpack_from("<I", data, len(data) - 4)
    entry = 8 if version == 4 else 4
    table = len(data) - 4 - count * entry
    if count == 0 or table < 4:
        raise _error(
            path,
            f"the mesh table at the end of the file claims {count} meshes, which do not fit in "
            f"{len(data)} bytes; the file is truncated or corrupt",
            "the last 4 bytes",
        )
    offsets = list(struct.unpack_from(f"<{count}{'Q' if version == 4 else 'I'}", data, table))
    for i, offset in enumerate(offsets):
        if offset > table - 4 or (i and offset <= offsets[i - 1]):
            raise _error(path, f"mesh {i}'s offset {offset} is outside the file", "mesh table")
    offsets.append(table)
    return version, offsets


def read_serialized(path: str | os.PathLike[str], index: int = 0) -> SerializedMesh:
    """Mesh ``index`` (from 0) of a .serialized file."""
    try:
        data = Path(path).read_bytes()
    except OSError as error:
        raise _error(path, f"cannot read the file ({error.strerror or error})") from error
    version, offsets = mesh_count(path, data)
    count = len(offsets) - 1
    if not 0 <= index < count:
        raise _error(
            path,
            f"shape_index {index} is out of range: the file holds {count} meshes (0-{count - 1})",
        )
    start, end = offsets[index], offsets[index + 1]
    where = f"mesh {index} (bytes {start}-{end - 1})"
    magic, mesh_version = struct.unpack_from("<HH", data, start)
    if magic != MAGIC or mesh_version != version:
        raise _error(path, "the mesh does not start with the .serialized header", where)
    compressed = data[start + 4 : end]
    stream = _Stream(path, compressed, where)
    flags = stream.unpack("<I")[0]
    if flags & ~_KNOWN_FLAGS or bool(flags & _SINGLE) == bool(flags & _DOUBLE):
        raise _error(path, f"unknown or contradictory flags {flags:#x}", where)
    name = ""
    if version == 4:
        name = stream.name()
    vertices, triangles = stream.unpack("<QQ")
    real = np.dtype("<f8" if flags & _DOUBLE else "<f4")
    index_type = np.dtype("<u8" if vertices > 2**32 else "<u4")
    per_vertex = 3 + 3 * bool(flags & _HAS_NORMALS) + 2 * bool(flags & _HAS_UVS)
    per_vertex += 3 * bool(flags & _HAS_COLORS)
    needed = vertices * per_vertex * real.itemsize + triangles * 3 * index_type.itemsize
    if needed > _DEFLATE_MAX_RATIO * len(compressed) + 1024:
        raise _error(
            path,
            f"the header claims {vertices} vertices and {triangles} triangles ({needed} bytes), "
            f"more than the {len(compressed)} compressed bytes can hold; the file is corrupt",
            where,
        )
    if vertices >= 2**32:
        raise _error(path, f"{vertices} vertices; fiiRay meshes hold fewer than 2^32", where)
    positions = stream.array(real, vertices * 3, "positions").reshape(-1, 3)
    normals = uvs = colors = None
    if flags & _HAS_NORMALS:
        normals = stream.array(real, vertices * 3, "normals").reshape(-1, 3)
    if flags & _HAS_UVS:
        uvs = stream.array(real, vertices * 2, "uvs").reshape(-1, 2)
    if flags & _HAS_COLORS:
        colors = stream.array(real, vertices * 3, "colours").reshape(-1, 3).astype(np.float32)
    indices = stream.array(index_type, triangles * 3, "indices").reshape(-1, 3)
    problem = index_problem(indices, int(vertices))
    if problem:
        raise _error(path, problem, where)
    mesh = MeshData(positions, indices, normals, uvs, name=name or Path(path).stem)
    check_mesh(mesh, path, where)
    return SerializedMesh(mesh, colors, bool(flags & _FACE_NORMALS))


class _Stream:
    """The zlib stream of one mesh, decompressed only as far as each read needs."""

    def __init__(self, path: str | os.PathLike[str], compressed: bytes, where: str) -> None:
        self.path, self.where = path, where
        self.inflater = zlib.decompressobj()
        self.pending = compressed
        self.buffer = b""

    def read(self, size: int, what: str) -> bytes:
        while len(self.buffer) < size:
            try:
                chunk = self.inflater.decompress(self.pending, size - len(self.buffer))
            except zlib.error as error:
                raise _error(
                    self.path, f"the compressed data is corrupt ({error})", self.where
                ) from None
            self.pending = self.inflater.unconsumed_tail
            if not chunk:
                raise _error(
                    self.path,
                    f"the compressed data ends before the {what}; the file is truncated",
                    self.where,
                )
            self.buffer += chunk
        out, self.buffer = self.buffer[:size], self.buffer[size:]
        return out

    def unpack(self, fmt: str) -> tuple[int, ...]:
        return struct.unpack(fmt, self.read(struct.calcsize(fmt), "header"))

    def name(self) -> str:
        raw = b""
        while not raw.endswith(b"\0"):
            raw += self.read(1, "mesh name")
            if len(raw) > _MAX_NAME:
                raise _error(self.path, "the mesh name is not terminated", self.where)
        return raw[:-1].decode("utf-8", errors="replace")

    def array(self, dtype: np.dtype, count: int, what: str) -> np.ndarray:
        return np.frombuffer(self.read(count * dtype.itemsize, what), dtype=dtype, count=count)

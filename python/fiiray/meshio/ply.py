"""PLY meshes (ASCII and binary) through plyfile; polygons are fanned into triangles.

Read: element ``vertex`` with x, y, z, optional nx, ny, nz, a uv pair (u/v, s/t,
texture_u/texture_v or texture_s/texture_t) and a colour (red/green/blue, r/g/b or
color_0/color_1/color_2: 8- and 16-bit integers are sRGB-encoded, as Blender and scanners
write them, and decoded to linear; floats are linear, as Mitsuba reads them); element ``face``
with the list property ``vertex_indices`` (or ``vertex_index``). Other elements and properties
are ignored, as PLY intends (they carry data for other programs).
"""

from __future__ import annotations

import io
import os
import re
from pathlib import Path

import numpy as np
import plyfile

from fiiray.errors import SceneError
from fiiray.meshio.mesh_data import MeshData, check_mesh, index_problem
from fiiray.meshio.polygons import fan_triangulate
from fiiray.srgb import srgb_eotf

__all__ = ["read_ply", "write_ply"]

_FACE_LISTS = ("vertex_indices", "vertex_index")
_UV_NAMES = (("u", "v"), ("s", "t"), ("texture_u", "texture_v"), ("texture_s", "texture_t"))
_COLOR_NAMES = (("red", "green", "blue"), ("r", "g", "b"), ("color_0", "color_1", "color_2"))


def read_ply(path: str | os.PathLike[str]) -> MeshData:
    """Read a PLY file; the mesh is named after the file (without extension)."""
    ply = _read(path)
    if "vertex" not in ply:
        raise SceneError(
            "the file has no 'vertex' element; it is not a mesh PLY", file=path, location="header"
        )
    vertex = ply["vertex"].data
    names = set(vertex.dtype.names or ())
    missing = {"x", "y", "z"} - names
    if missing:
        raise SceneError(
            f"the 'vertex' element lacks the properties {', '.join(sorted(missing))}",
            file=path,
            location="header",
        )
    positions = _columns(vertex, ("x", "y", "z"))
    normals = _columns(vertex, ("nx", "ny", "nz")) if {"nx", "ny", "nz"} <= names else None
    uv_names = next((pair for pair in _UV_NAMES if set(pair) <= names), None)
    uvs = _columns(vertex, uv_names) if uv_names else None
    color_names = next((names3 for names3 in _COLOR_NAMES if set(names3) <= names), None)
    colors = _colors(vertex, color_names) if color_names else None

    indices = _triangles(path, ply)
    location = "element 'face'"
    problem = index_problem(indices, positions.shape[0])
    if problem:
        raise SceneError(problem, file=path, location=location)
    mesh = MeshData(positions, indices, normals, uvs, name=Path(path).stem, colors=colors)
    check_mesh(mesh, path, "element 'vertex'")
    return mesh


def _colors(vertex: np.ndarray, names: tuple[str, str, str]) -> np.ndarray:
    """Linear RGB colours: integer channels are sRGB-encoded fractions of their type's maximum."""
    dtype = vertex.dtype[names[0]]
    if not np.issubdtype(dtype, np.integer):
        return _columns(vertex, names)
    encoded = _columns(vertex, names) / float(np.iinfo(dtype).max)
    return srgb_eotf(np.clip(encoded, 0.0, 1.0)).astype(np.float32)


def _read(path: str | os.PathLike[str]) -> plyfile.PlyData:
    # Binary triangle meshes load by memory map when plyfile is told the list length; plyfile
    # verifies every length and raises if a face is not a triangle, and then the general
    # (per-face, inside plyfile) reader runs instead.
    fixed = {"face": dict.fromkeys(_FACE_LISTS, 3)}
    try:
        _check_element_counts(path)
        try:
            ply = plyfile.PlyData.read(str(path), known_list_len=fixed)
        except plyfile.PlyElementParseError as error:
            if "unexpected list length" not in str(error):
                raise
            ply = plyfile.PlyData.read(str(path))
        # Copy out of a memory map so the arrays do not keep the file open.
        for element in ply.elements:
            if isinstance(element.data, np.memmap):
                element.data = np.array(element.data)
        return ply
    except plyfile.PlyHeaderParseError as error:
        line = getattr(error, "line", None)
        raise SceneError(
            f"bad PLY header: {error}; the file is damaged or not a PLY file",
            file=path,
            location=f"header line {line}" if line else "header",
        ) from error
    except plyfile.PlyElementParseError as error:
        element = getattr(getattr(error, "element", None), "name", "?")
        row = getattr(error, "row", None)
        raise SceneError(
            f"bad PLY data: {getattr(error, 'message', error)}; the file is truncated or "
            "damaged, re-export it",
            file=path,
            location=f"element '{element}', row {row}" if row is not None else None,
        ) from error
    except (OSError, ValueError, OverflowError) as error:
        # OverflowError: plyfile converts ASCII list lengths with numpy, which refuses a
        # value its type cannot hold ('-11' for a uchar length) with OverflowError.
        raise SceneError(f"cannot read the PLY file: {error}", file=path) from error


def _check_element_counts(path: str | os.PathLike[str]) -> None:
    """Refuse an element count larger than the bytes after the header (every row takes at
    least one), before plyfile allocates an array of that many rows: a damaged header that
    claims 4294967295 faces made it ask for 32 GiB."""
    try:
        size = os.path.getsize(path)
        with open(path, "rb") as stream:
            header = stream.read(1 << 20)
    except OSError:
        return  # plyfile's own open reports it with its reason
    end = header.find(b"end_header")
    if end < 0:
        return  # no header end: plyfile reports the bad header
    data_bytes = size - end - len(b"end_header")
    for number, line in enumerate(header[:end].splitlines(), 1):
        fields = line.split()
        if len(fields) == 3 and fields[0] == b"element" and fields[2].isdigit():
            count = int(fields[2])
            if count > data_bytes:
                # A header that is wrong in another way reports that first, as without this
                # check: plyfile parses it with every count zeroed (nothing to allocate).
                zeroed = re.sub(rb"(?m)^(element[ \t]+\S+[ \t]+)\d+", rb"\g<1>0", header[:end])
                plyfile.PlyData.read(io.BytesIO(zeroed + b"end_header\n"))
                raise SceneError(
                    f"the header declares {count} '{fields[1].decode(errors='replace')}' "
                    f"elements but only {data_bytes} bytes follow it; the file is truncated "
                    "or damaged, re-export it",
                    file=path,
                    location=f"header line {number}",
                )


def _columns(data: np.ndarray, names: tuple[str, ...]) -> np.ndarray:
    return np.column_stack([data[name] for name in names]).astype(np.float32)


def _triangles(path: str | os.PathLike[str], ply: plyfile.PlyData) -> np.ndarray:
    if "face" not in ply:
        return np.empty((0, 3), dtype=np.int64)
    face = ply["face"].data
    list_name = next((n for n in _FACE_LISTS if n in (face.dtype.names or ())), None)
    if list_name is None:
        raise SceneError(
            "the 'face' element has no 'vertex_indices' list", file=path, location="header"
        )
    lists = face[list_name]
    if lists.dtype != object:  # memory-mapped triangles: already (F, 3)
        return lists.astype(np.int64).reshape(-1, 3)
    if lists.size == 0:
        return np.empty((0, 3), dtype=np.int64)
    # One array object per face is what plyfile hands over for mixed polygons; map(len) and
    # concatenate walk them in C, and the fan works per polygon size.
    sizes = np.fromiter(map(len, lists), dtype=np.int64, count=lists.size)
    if sizes.min() < 3:
        face_row = int(np.flatnonzero(sizes < 3)[0])
        raise SceneError(
            f"face {face_row} has {int(sizes[face_row])} vertices; a face needs at least 3 "
            "(remove points and edges before export)",
            file=path,
            location=f"element 'face', row {face_row}",
        )
    corners = np.concatenate(lists).astype(np.int64)
    return fan_triangulate(corners, sizes)


def write_ply(path: str | os.PathLike[str], mesh: MeshData, *, binary: bool = True) -> None:
    """Write ``mesh`` as PLY (binary little-endian by default, else ASCII)."""
    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")]
    columns = [mesh.positions]
    if mesh.normals is not None:
        fields += [("nx", "<f4"), ("ny", "<f4"), ("nz", "<f4")]
        columns.append(mesh.normals)
    if mesh.uvs is not None:
        fields += [("u", "<f4"), ("v", "<f4")]
        columns.append(mesh.uvs)
    if mesh.colors is not None:
        fields += [("red", "<f4"), ("green", "<f4"), ("blue", "<f4")]  # floats: linear
        columns.append(mesh.colors)
    vertex = np.empty(mesh.vertex_count, dtype=fields)
    for name, column in zip((name for name, _ in fields), np.hstack(columns).T, strict=True):
        vertex[name] = column
    face = np.empty(mesh.triangle_count, dtype=[("vertex_indices", "<u4", (3,))])
    face["vertex_indices"] = mesh.indices
    plyfile.PlyData(
        [
            plyfile.PlyElement.describe(vertex, "vertex"),
            plyfile.PlyElement.describe(
                face, "face", len_types={"vertex_indices": "u1"}, val_types={"vertex_indices": "u4"}
            ),
        ],
        text=not binary,
        byte_order="<",
    ).write(str(path))

"""Mesh formats: every reader against files written independently of our writers (bytes by
struct, text by hand, PLY by plyfile), every writer round-tripped, and the four formats shown
to load the same triangles. Error cases check that the SceneError names the file and place."""

from __future__ import annotations

import pickle
import struct
from itertools import product
from pathlib import Path

import numpy as np
import plyfile
import pytest

from fiiray import _native
from fiiray.errors import SceneError
from fiiray.meshio import (
    MeshData,
    read_bmsh,
    read_mesh,
    read_meshes,
    read_msh,
    read_obj,
    read_ply,
    write_bmsh,
    write_msh,
    write_obj,
    write_ply,
)
from fiiray.meshio.bmsh import MAGIC
from fiiray.meshio.polygons import fan_triangulate


def grid_mesh(n: int = 4, seed: int = 0) -> MeshData:
    """An n x n vertex grid with jittered float32 positions, unit normals and uvs."""
    rng = np.random.default_rng(seed)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    positions = np.stack([i, j, rng.random((n, n))], axis=-1).reshape(-1, 3)
    positions = (positions + rng.random(positions.shape) * 0.1).astype(np.float32)
    normals = rng.standard_normal((n * n, 3)).astype(np.float32)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    uvs = rng.random((n * n, 2)).astype(np.float32)
    a = (i[:-1, :-1] * n + j[:-1, :-1]).ravel()
    indices = np.concatenate(
        [np.stack([a, a + n, a + n + 1], 1), np.stack([a, a + n + 1, a + 1], 1)]
    )
    return MeshData(positions, indices, normals, uvs, name="grid")


def corner_values(mesh: MeshData) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """Per-triangle corner attributes: equal for equal triangles whatever the vertex order."""
    idx = mesh.indices
    return (
        mesh.positions[idx],
        None if mesh.normals is None else mesh.normals[idx],
        None if mesh.uvs is None else mesh.uvs[idx],
    )


def assert_same_triangles(actual: MeshData, expected: MeshData) -> None:
    for got, want in zip(corner_values(actual), corner_values(expected), strict=True):
        if want is None:
            assert got is None
        else:
            assert got is not None
            np.testing.assert_array_equal(got, want)


def assert_error(error: pytest.ExceptionInfo[SceneError], path: Path, *phrases: str) -> None:
    text = str(error.value)
    assert error.value.file is not None and Path(error.value.file) == path, text
    assert str(path) in text
    for phrase in phrases:
        assert phrase in text, f"{phrase!r} not in {text!r}"


# --------------------------------------------------------------------------- MeshData


def test_mesh_data_coerces_dtypes_and_checks_shapes() -> None:
    mesh = MeshData([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.array([[0, 1, 2]], dtype=np.int64))
    assert mesh.positions.dtype == np.float32 and mesh.indices.dtype == np.uint32
    assert mesh.positions.flags.c_contiguous
    with pytest.raises(ValueError, match="indices"):
        MeshData(mesh.positions, np.array([[0, 1, -1]]))  # must not wrap to 4294967295
    with pytest.raises(ValueError, match="shape"):
        MeshData(mesh.positions, np.array([0, 1, 2, 3]))
    with pytest.raises(ValueError, match="normals"):
        MeshData(mesh.positions, mesh.indices, normals=np.zeros((2, 3)))


def test_fan_triangulation_keeps_polygon_order_and_winding() -> None:
    corners = np.array([10, 11, 12, 20, 21, 22, 23, 30, 31, 32, 33, 34, 40, 41, 42])
    sizes = np.array([3, 4, 5, 3])
    expected = [
        [10, 11, 12],
        [20, 21, 22],
        [20, 22, 23],
        [30, 31, 32],
        [30, 32, 33],
        [30, 33, 34],
        [40, 41, 42],
    ]
    assert fan_triangulate(corners, sizes).tolist() == expected
    with pytest.raises(ValueError):
        fan_triangulate(np.arange(2), np.array([2]))


def test_scene_error_pickles_with_its_fields() -> None:
    error = SceneError("broken; fix it", file="a/b.msh", location="line 3, <mesh>")
    copy = pickle.loads(pickle.dumps(error))
    assert (copy.file, copy.location, copy.message) == (
        "a/b.msh",
        "line 3, <mesh>",
        "broken; fix it",
    )
    assert str(copy) == str(error) == "a/b.msh, line 3, <mesh>: broken; fix it"
    assert isinstance(copy, ValueError)


# --------------------------------------------------------------------------- .bmsh


def bmsh_bytes(
    mesh: MeshData,
    *,
    normals: bool = True,
    uvs: bool = True,
    magic: bytes = b"FIIBMSH\0",
    version: int = 1,
    flags: int | None = None,
) -> bytes:
    """A .bmsh file assembled from the documented layout, independently of write_bmsh."""
    if flags is None:
        flags = (1 if normals else 0) | (2 if uvs else 0)
    data = struct.pack("<8sIIQQ", magic, version, flags, mesh.vertex_count, mesh.triangle_count)
    data += mesh.positions.astype("<f4").tobytes()
    if normals:
        data += mesh.normals.astype("<f4").tobytes()
    if uvs:
        data += mesh.uvs.astype("<f4").tobytes()
    return data + mesh.indices.astype("<u4").tobytes()


@pytest.mark.parametrize(("normals", "uvs"), list(product([False, True], repeat=2)))
def test_bmsh_reads_the_documented_layout(tmp_path: Path, normals: bool, uvs: bool) -> None:
    mesh = grid_mesh()
    path = tmp_path / "grid.bmsh"
    path.write_bytes(bmsh_bytes(mesh, normals=normals, uvs=uvs))
    loaded = read_bmsh(path)
    np.testing.assert_array_equal(loaded.positions, mesh.positions)
    np.testing.assert_array_equal(loaded.indices, mesh.indices)
    assert loaded.indices.dtype == np.uint32 and loaded.positions.dtype == np.float32
    if normals:
        np.testing.assert_array_equal(loaded.normals, mesh.normals)
    else:
        assert loaded.normals is None
    if uvs:
        np.testing.assert_array_equal(loaded.uvs, mesh.uvs)
    else:
        assert loaded.uvs is None
    assert loaded.name == "grid"
    loaded.positions[0, 0] = 5.0  # arrays are writable, not views of read-only bytes


def test_bmsh_writer_produces_the_documented_bytes(tmp_path: Path) -> None:
    mesh = grid_mesh()
    path = tmp_path / "out.bmsh"
    write_bmsh(path, mesh)
    assert path.read_bytes() == bmsh_bytes(mesh)
    without = MeshData(mesh.positions, mesh.indices)
    write_bmsh(path, without)
    assert path.read_bytes() == bmsh_bytes(without, normals=False, uvs=False)
    assert path.read_bytes()[:8] == MAGIC


@pytest.mark.parametrize(
    ("change", "phrases"),
    [
        (lambda d: b"NOTBMSH\0" + d[8:], ["header", "magic"]),
        (lambda d: d[:8] + struct.pack("<I", 2) + d[12:], ["header", "version 2"]),
        (lambda d: d[:12] + struct.pack("<I", 9) + d[16:], ["header", "flags 0x9"]),
        (lambda d: d[:-4], ["header", "truncated"]),
        (lambda d: d + b"\0\0\0\0", ["header", "bytes"]),
        (lambda d: d[:20], ["header", "shorter than the 32-byte"]),
        (lambda d: d[:16] + struct.pack("<Q", 2**40) + d[24:], ["header", "does not fit"]),
    ],
)
def test_bmsh_damaged_header_is_reported(tmp_path: Path, change, phrases: list[str]) -> None:
    path = tmp_path / "bad.bmsh"
    path.write_bytes(change(bmsh_bytes(grid_mesh())))
    with pytest.raises(SceneError) as error:
        read_bmsh(path)
    assert_error(error, path, *phrases)


def test_bmsh_infinite_vertex_and_bad_index_are_reported(tmp_path: Path) -> None:
    mesh = grid_mesh()
    positions = mesh.positions.copy()
    positions[5, 1] = np.inf
    path = tmp_path / "inf.bmsh"
    path.write_bytes(bmsh_bytes(MeshData(positions, mesh.indices, mesh.normals, mesh.uvs)))
    with pytest.raises(SceneError) as error:
        read_bmsh(path)
    assert_error(error, path, "vertex 5", "NaN or infinite position")

    indices = mesh.indices.copy()
    indices[3, 2] = 16  # the grid has 16 vertices: 0..15
    path = tmp_path / "index.bmsh"
    path.write_bytes(bmsh_bytes(MeshData(mesh.positions, indices, mesh.normals, mesh.uvs)))
    with pytest.raises(SceneError) as error:
        read_bmsh(path)
    assert_error(error, path, "triangle 3 indexes vertex 16", "16 vertices")


# --------------------------------------------------------------------------- .msh


MSH_TEXT = """<?xml version="1.0"?>
<meshes version="1">
  <!-- a comment is fine -->
  <mesh name="tri" material="white">
    <positions count="3">0 0 0   1 0 0
      0 1 0</positions>
    <triangles count="1">0 1 2</triangles>
  </mesh>
  <mesh name="quad">
    <positions>0 0 0 1 0 0 1 1 0 0 1 0</positions>
    <normals count="4">0 0 1 0 0 1 0 0 1 0 0 1</normals>
    <uvs>0 0 1 0 1 1 0 1</uvs>
    <triangles>0 1 2 0 2 3</triangles>
  </mesh>
</meshes>
"""


def test_msh_reads_hand_written_text(tmp_path: Path) -> None:
    path = tmp_path / "two.msh"
    path.write_text(MSH_TEXT)
    tri, quad = read_msh(path)
    assert (tri.name, tri.material, quad.name, quad.material) == ("tri", "white", "quad", None)
    np.testing.assert_array_equal(tri.positions, [[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    np.testing.assert_array_equal(tri.indices, [[0, 1, 2]])
    assert tri.normals is None and tri.uvs is None
    np.testing.assert_array_equal(quad.indices, [[0, 1, 2], [0, 2, 3]])
    np.testing.assert_array_equal(quad.normals, np.tile([0, 0, 1], (4, 1)))
    np.testing.assert_array_equal(quad.uvs, [[0, 0], [1, 0], [1, 1], [0, 1]])
    assert read_mesh(path, "quad").triangle_count == 2


def test_msh_writer_round_trips_bit_for_bit(tmp_path: Path) -> None:
    mesh = grid_mesh(seed=3)
    tiny = MeshData(
        np.array([[1e-38, -3.4e38, 0.1], [1, 2, 3], [np.float32(1) / 3, 2e-45, 7]]),
        [[0, 1, 2]],
        name="tiny",
        material="m",
    )
    path = tmp_path / "out.msh"
    write_msh(path, [mesh, tiny])
    loaded = read_msh(path)
    for got, want in zip(loaded, [mesh, tiny], strict=True):
        assert (got.name, got.material) == (want.name, want.material)
        np.testing.assert_array_equal(got.positions, want.positions)
        np.testing.assert_array_equal(got.indices, want.indices)
        for a, b in ((got.normals, want.normals), (got.uvs, want.uvs)):
            assert (a is None) == (b is None)
            if b is not None:
                np.testing.assert_array_equal(a, b)


def _msh(body: str) -> str:
    return f'<?xml version="1.0"?>\n<meshes version="1">\n{body}\n</meshes>\n'


GOOD = "<positions>0 0 0 1 0 0 0 1 0</positions><triangles>0 1 2</triangles>"


@pytest.mark.parametrize(
    ("body", "phrases"),
    [
        (
            f'<mesh name="a">\n{GOOD}</mesh>\n<mesh name="a">{GOOD}</mesh>',
            ["line 5", "'a' is already used on line 3"],
        ),
        (
            '<mesh name="a">\n<positions count="4">0 0 0 1 0 0 0 1 0</positions>'
            "<triangles>0 1 2</triangles></mesh>",
            ["line 4", "<positions>", 'count="4"'],
        ),
        (
            '<mesh name="a">\n<positions>0 0 0 1 0 0 0 1</positions>'
            "<triangles>0 1 2</triangles></mesh>",
            ["line 4", "not a multiple of 3"],
        ),
        (
            '<mesh name="a">\n<positions>0 0 0 1 0 0\n 0 1 zero</positions>'
            "<triangles>0 1 2</triangles></mesh>",
            ["line 4", "value 9 ('zero')"],
        ),
        (
            '<mesh name="a"><positions>0 0 0 1 0 0 0 1 0</positions>\n'
            "<triangles>0 1 2.5</triangles></mesh>",
            ["line 4", "<triangles>", "'2.5'", "whole"],
        ),
        (
            '<mesh name="a"><positions>0 0 0 1 0 0 0 1 0</positions>\n'
            "<triangles>0 1 -2</triangles></mesh>",
            ["line 4", "negative index -2"],
        ),
        (
            '<mesh name="a"><positions>0 0 0 1 0 0 0 1 0</positions>\n'
            "<triangles>0 1 2 2 1 3</triangles></mesh>",
            ["line 4", "triangle 1 indexes vertex 3"],
        ),
        (
            '<mesh name="a">\n<positions>0 0 0 nan 0 0 0 1 0</positions>'
            "<triangles>0 1 2</triangles></mesh>",
            ['line 3, <mesh name="a">', "vertex 1", "NaN"],
        ),
        (
            '<mesh name="a">\n<positions>0 0 0 1 0 0 0 1 0</positions>'
            "<normals>0 0 1</normals><triangles>0 1 2</triangles></mesh>",
            ["<normals>", "one per vertex"],
        ),
        (
            f'<mesh name="a">\n<position>0 0 0</position>{GOOD}</mesh>',
            ["line 4", "unknown element <position>"],
        ),
        (f'<mesh name="a" materail="x">{GOOD}</mesh>', ["line 3", "unknown attribute 'materail'"]),
        (f"<mesh>{GOOD}</mesh>", ["line 3", "no name"]),
        ('<mesh name="a"><triangles>0 1 2</triangles></mesh>', ["line 3", "no <positions>"]),
        (f'<mesh name="a">{GOOD}<positions>0 0 0</positions></mesh>', ["given twice"]),
        (f'<mesh name="a">{GOOD}</mesh>\n<mesh name="b">{GOOD}', ["line 5", "malformed XML"]),
    ],
)
def test_msh_errors_name_file_line_and_element(
    tmp_path: Path, body: str, phrases: list[str]
) -> None:
    path = tmp_path / "bad.msh"
    path.write_text(_msh(body))
    with pytest.raises(SceneError) as error:
        read_msh(path)
    assert_error(error, path, *phrases)


def test_msh_wrong_root_and_version(tmp_path: Path) -> None:
    path = tmp_path / "root.msh"
    path.write_text("<scene/>")
    with pytest.raises(SceneError) as error:
        read_msh(path)
    assert_error(error, path, "line 1", "<meshes")
    path.write_text('<meshes version="9"/>')
    with pytest.raises(SceneError) as error:
        read_msh(path)
    assert_error(error, path, "version '9'")


# --------------------------------------------------------------------------- .ply


def _ply_faces(faces: list[list[int]], name: str = "vertex_indices") -> plyfile.PlyElement:
    data = np.empty(len(faces), dtype=[(name, object)])
    data[name] = [np.array(f, dtype=np.int32) for f in faces]
    return plyfile.PlyElement.describe(data, "face")


def _ply_vertices(mesh: MeshData, uv_names: tuple[str, str] = ("u", "v")) -> plyfile.PlyElement:
    fields = [(c, "f4") for c in ("x", "y", "z", "nx", "ny", "nz", *uv_names)]
    vertex = np.empty(mesh.vertex_count, dtype=fields)
    for k, c in enumerate("xyz"):
        vertex[c] = mesh.positions[:, k]
        vertex["n" + c] = mesh.normals[:, k]
    vertex[uv_names[0]], vertex[uv_names[1]] = mesh.uvs[:, 0], mesh.uvs[:, 1]
    return plyfile.PlyElement.describe(vertex, "vertex")


POLYGONS = [[0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7], [4, 5, 9, 13, 12], [5, 6, 10]]
POLYGON_TRIANGLES = [
    [0, 1, 5],
    [0, 5, 4],
    [1, 2, 6],
    [1, 6, 5],
    [2, 3, 7],
    [4, 5, 9],
    [4, 9, 13],
    [4, 13, 12],
    [5, 6, 10],
]


@pytest.mark.parametrize("text", [True, False], ids=["ascii", "binary"])
def test_ply_polygons_are_fanned_in_order(tmp_path: Path, text: bool) -> None:
    mesh = grid_mesh()
    path = tmp_path / "poly.ply"
    plyfile.PlyData([_ply_vertices(mesh, ("s", "t")), _ply_faces(POLYGONS)], text=text).write(
        str(path)
    )
    loaded = read_ply(path)
    assert loaded.indices.tolist() == POLYGON_TRIANGLES
    np.testing.assert_array_equal(loaded.positions, mesh.positions)
    np.testing.assert_array_equal(loaded.normals, mesh.normals)
    np.testing.assert_array_equal(loaded.uvs, mesh.uvs)


@pytest.mark.parametrize("text", [True, False], ids=["ascii", "binary"])
def test_ply_triangle_files_read_exactly(tmp_path: Path, text: bool) -> None:
    # Binary triangle files take plyfile's memory-mapped path, the rest its general reader.
    mesh = grid_mesh(5)
    path = tmp_path / "tri.ply"
    plyfile.PlyData(
        [_ply_vertices(mesh), _ply_faces(mesh.indices.tolist(), "vertex_index")], text=text
    ).write(str(path))
    loaded = read_ply(path)
    np.testing.assert_array_equal(loaded.indices, mesh.indices)
    np.testing.assert_array_equal(loaded.positions, mesh.positions)
    np.testing.assert_array_equal(loaded.uvs, mesh.uvs)


def test_ply_big_endian(tmp_path: Path) -> None:
    mesh = grid_mesh(3)
    path = tmp_path / "big.ply"
    plyfile.PlyData([_ply_vertices(mesh), _ply_faces(mesh.indices.tolist())], byte_order=">").write(
        str(path)
    )
    assert b"binary_big_endian" in path.read_bytes()[:100]
    loaded = read_ply(path)
    assert loaded.positions.dtype == np.float32 and loaded.positions.dtype.isnative
    np.testing.assert_array_equal(loaded.positions, mesh.positions)
    np.testing.assert_array_equal(loaded.indices, mesh.indices)


@pytest.mark.parametrize("binary", [True, False])
def test_ply_writer_round_trips(tmp_path: Path, binary: bool) -> None:
    mesh = grid_mesh(6, seed=2)
    path = tmp_path / "out.ply"
    write_ply(path, mesh, binary=binary)
    assert (b"binary_little_endian" in path.read_bytes()[:200]) == binary
    loaded = read_ply(path)
    for a, b in ((loaded.positions, mesh.positions), (loaded.indices, mesh.indices)):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(loaded.normals, mesh.normals)
    np.testing.assert_array_equal(loaded.uvs, mesh.uvs)


def test_ply_errors(tmp_path: Path) -> None:
    mesh = grid_mesh()
    path = tmp_path / "bad.ply"
    plyfile.PlyData([_ply_vertices(mesh), _ply_faces([[0, 1, 2], [3, 4]])], text=True).write(
        str(path)
    )
    with pytest.raises(SceneError) as error:
        read_ply(path)
    assert_error(error, path, "element 'face', row 1", "face 1 has 2 vertices")

    plyfile.PlyData([_ply_vertices(mesh), _ply_faces([[0, 1, 2], [3, 4, 99]])]).write(str(path))
    with pytest.raises(SceneError) as error:
        read_ply(path)
    assert_error(error, path, "element 'face'", "triangle 1 indexes vertex 99")

    plyfile.PlyData([_ply_vertices(mesh), _ply_faces([[0, 1, -1]])]).write(str(path))
    with pytest.raises(SceneError) as error:
        read_ply(path)
    assert_error(error, path, "negative index -1")

    path.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 3\nproperty flot x\nend_header\n")
    with pytest.raises(SceneError) as error:
        read_ply(path)
    assert_error(error, path, "header", "bad PLY header")

    write_ply(path, mesh)
    path.write_bytes(path.read_bytes()[:-7])  # truncate the last face
    with pytest.raises(SceneError) as error:
        read_ply(path)
    assert_error(error, path, "bad PLY data")


# --------------------------------------------------------------------------- .obj


OBJ_TEXT = (
    "# a comment line\r\n"
    "mtllib ignored.mtl\r\n"
    "o thing\r\n"
    "v 0 0 0\r\n"
    "v 1 0 0   # a trailing comment\r\n"
    "\tv 1 1 0 1.0\r\n"  # leading tab and a w component
    "v 0 1 0 0.5 0.5 0.5\r\n"  # vertex colours are ignored
    "vt 0 0\r\nvt 1 0\r\nvt 1 1\r\nvt 0 1\r\n"
    "vn 0 0 1\r\n"
    "g group1\r\nusemtl red\r\ns off\r\n"
    "f 1/1/1 2/2/1 3/3/1 4/4/1\r\n"
    "v 2 0 0\r\nv 2 1 0\r\nv 3 0.5 0\r\n"
    "f -3/-2/-1 -2/-3/-1 -1/-1/-1 -4/-1/-1 3/3/1\r\n"
    "l 1 2\r\n"
)


def test_obj_polygons_negative_indices_and_deindexing(tmp_path: Path) -> None:
    path = tmp_path / "poly.obj"
    path.write_bytes(OBJ_TEXT.encode())
    mesh = read_obj(path)
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [2, 1, 0], [3, 0.5, 0]])
    vt = np.array([[0, 0], [1, 0], [1, 1], [0, 1]])
    # Corners as (v, vt) pairs, 0-based; the second face resolves -3 -> v 5, -2 -> vt 3, ...
    corners = [(0, 0), (1, 1), (2, 2), (3, 3), (4, 2), (5, 1), (6, 3), (3, 3), (2, 2)]
    faces = [[0, 1, 2, 3], [4, 5, 6, 7, 8]]
    triangles = [[f[0], f[k], f[k + 1]] for f in faces for k in range(1, len(f) - 1)]
    expected_positions = v[[corners[c][0] for t in triangles for c in t]].reshape(-1, 3, 3)
    expected_uvs = vt[[corners[c][1] for t in triangles for c in t]].reshape(-1, 3, 2)
    np.testing.assert_array_equal(mesh.positions[mesh.indices], expected_positions)
    np.testing.assert_array_equal(mesh.uvs[mesh.indices], expected_uvs)
    np.testing.assert_array_equal(mesh.normals, np.tile([0, 0, 1], (mesh.vertex_count, 1)))
    # Shared (v, vt, vn) corners become one vertex each: 7 distinct combinations.
    assert mesh.vertex_count == 7
    assert mesh.indices.tolist() == [[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 3], [4, 3, 2]]


@pytest.mark.parametrize(
    ("faces", "has_uvs", "has_normals"),
    [
        ("f 1 2 3\nf 1 3 4\n", False, False),
        ("f 1/1 2/2 3/3\nf 1/1 3/3 4/4\n", True, False),
        ("f 1//1 2//1 3//1\nf 1//1 3//1 4//1\n", False, True),
        ("f 1/4/1 2/3/1 3/2/1 4/1/1\n", True, True),
        ("f 1/1 2 3\nf 1 3 4\n", False, False),  # uvs on some corners only: dropped
    ],
)
def test_obj_corner_forms(tmp_path: Path, faces: str, has_uvs: bool, has_normals: bool) -> None:
    path = tmp_path / "forms.obj"
    head = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
    path.write_text(head + faces)
    mesh = read_obj(path)
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=np.float32)
    np.testing.assert_array_equal(mesh.positions[mesh.indices], square[[[0, 1, 2], [0, 2, 3]]])
    assert (mesh.uvs is not None) == has_uvs
    assert (mesh.normals is not None) == has_normals
    if faces.startswith("f 1/4/1"):
        vt = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=np.float32)
        np.testing.assert_array_equal(mesh.uvs[mesh.indices], vt[[[3, 2, 1], [3, 1, 0]]])


def test_obj_writer_round_trips(tmp_path: Path) -> None:
    mesh = grid_mesh(5, seed=4)
    for normals, uvs in product([None, mesh.normals], [None, mesh.uvs]):
        variant = MeshData(mesh.positions, mesh.indices, normals, uvs)
        path = tmp_path / "out.obj"
        write_obj(path, variant)
        loaded = read_obj(path)
        np.testing.assert_array_equal(loaded.positions, variant.positions)
        np.testing.assert_array_equal(loaded.indices, variant.indices)
        assert_same_triangles(loaded, variant)


@pytest.mark.parametrize(
    ("text", "phrases"),
    [
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", ["line 4", "index 0", "count from 1"]),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 4\n", ["line 5", "'4'", "the file has 3"]),
        ("v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n", ["line 3", "'-3'", "2 before this face"]),
        ("v 0 0 0\nv 1 x 0\nv 0 1 0\nf 1 2 3\n", ["line 2", "'x' is not a number"]),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", ["line 4", "2 vertices"]),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf\n", ["line 4", "0 vertices"]),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/ 2 3\n", ["line 4", "'1/'"]),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2///3 3\n", ["line 4", "'2///3'"]),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2.5 3\n", ["line 4", "'2.5'", "whole number"]),
        ("v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", ["line 1", "at least 3 numbers"]),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n", ["line 5", "'vt'"]),
        ("v 0 0 0\nv inf 0 0\nv 0 1 0\nf 1 2 3\n", ["line 2", "NaN or infinite"]),
        ("v 0 0 0 \\\n 1\nv 1 0 0\n", ["line 1", "continuation"]),
    ],
)
def test_obj_errors_name_the_line(tmp_path: Path, text: str, phrases: list[str]) -> None:
    path = tmp_path / "bad.obj"
    path.write_text(text)
    with pytest.raises(SceneError) as error:
        read_obj(path)
    assert_error(error, path, *phrases)


def test_obj_with_classic_mac_line_ends(tmp_path: Path) -> None:
    path = tmp_path / "mac.obj"
    path.write_bytes(b"# old\rv 0 0 0\rv 1 0 0\rv 0 1 0\rf 1 2 3 # a triangle\r")
    mesh = read_obj(path)
    assert mesh.indices.tolist() == [[0, 1, 2]] and mesh.vertex_count == 3


def test_obj_without_faces_is_an_empty_mesh(tmp_path: Path) -> None:
    path = tmp_path / "points.obj"
    path.write_text("# nothing but points\nv 0 0 0\np 1\n")
    mesh = read_obj(path)
    assert mesh.triangle_count == 0 and mesh.vertex_count == 1


# --------------------------------------------------------------------------- all formats


def test_every_format_loads_the_same_triangles(tmp_path: Path) -> None:
    mesh = grid_mesh(7, seed=5)
    write_msh(tmp_path / "m.msh", [mesh])
    write_bmsh(tmp_path / "m.bmsh", mesh)
    write_ply(tmp_path / "m.ply", mesh)
    write_ply(tmp_path / "ascii.ply", mesh, binary=False)
    write_obj(tmp_path / "m.obj", mesh)
    for name in ("m.msh", "m.bmsh", "m.ply", "ascii.ply", "m.obj"):
        assert_same_triangles(read_mesh(tmp_path / name), mesh)


def test_dispatch_by_extension(tmp_path: Path) -> None:
    mesh = grid_mesh()
    write_bmsh(tmp_path / "UPPER.BMSH", mesh)
    assert read_mesh(tmp_path / "UPPER.BMSH").triangle_count == mesh.triangle_count
    (tmp_path / "mesh.stl").write_text("solid")
    with pytest.raises(SceneError) as error:
        read_mesh(tmp_path / "mesh.stl")
    assert_error(error, tmp_path / "mesh.stl", "'.stl'", ".msh, .bmsh, .ply, .obj")
    path = tmp_path / "two.msh"
    path.write_text(MSH_TEXT)
    assert [m.name for m in read_meshes(path)] == ["tri", "quad"]
    with pytest.raises(SceneError, match="holds 2 meshes"):
        read_mesh(path)
    with pytest.raises(SceneError, match="no mesh named 'x'"):
        read_mesh(path, "x")


def test_missing_file_is_a_scene_error(tmp_path: Path) -> None:
    for name in ("gone.msh", "gone.bmsh", "gone.ply", "gone.obj"):
        with pytest.raises(SceneError) as error:
            read_mesh(tmp_path / name)
        assert_error(error, tmp_path / name)


@pytest.mark.filterwarnings("ignore:loadtxt:UserWarning")  # plyfile, on damaged ASCII lists
@pytest.mark.parametrize("extension", [".msh", ".bmsh", ".ply", ".ascii.ply", ".obj"])
def test_damaged_files_raise_only_scene_errors(tmp_path: Path, extension: str) -> None:
    # Truncated, overwritten and random files must give a SceneError (or load), never another
    # exception: a bad file must not take a render farm worker down with a traceback.
    mesh = grid_mesh(5, seed=6)
    path = tmp_path / f"m{extension}"
    writers = {
        ".msh": lambda: write_msh(path, [mesh]),
        ".bmsh": lambda: write_bmsh(path, mesh),
        ".ply": lambda: write_ply(path, mesh),
        ".ascii.ply": lambda: write_ply(path, mesh, binary=False),
        ".obj": lambda: write_obj(path, mesh),
    }
    writers[extension]()
    original = path.read_bytes()
    rng = np.random.default_rng(7)
    for trial in range(150):
        data = bytearray(original)
        if trial % 3 == 0:
            data = data[: rng.integers(0, len(data))]
        elif trial % 3 == 1:
            for position in rng.integers(0, len(data), 4):
                data[position] = int(rng.integers(0, 256))
        else:
            data = bytearray(rng.integers(0, 256, rng.integers(0, 300)).astype(np.uint8))
        path.write_bytes(bytes(data))
        try:
            read_mesh(path)
        except SceneError as error:
            assert error.file == str(path)


@pytest.mark.parametrize("threads", [2, 3, 7])
def test_obj_stretches_parsed_in_parallel_give_the_same_mesh_and_errors(threads: int) -> None:
    # Negative indices that reach back across the stretches' seams, v/vt/vn combinations that
    # repeat in every stretch, and an error late in the file, at its line.
    rng = np.random.default_rng(threads)
    lines = []
    for nv in range(1, 401):
        lines.append(f"v {nv - 1} {rng.random():.6f} 0")
        lines.append(f"vt {rng.random():.4f} 0.5")
        if nv >= 4:
            corners = [f"{-rng.integers(1, nv)}/{-rng.integers(1, nv)}" for _ in range(3)]
            lines.append("f " + " ".join([*corners, f"{rng.integers(1, nv)}/1"]))
    text = ("\n".join(lines) + "\n").encode()
    whole = _native.parse_obj(text, threads=1)
    split = _native.parse_obj(text, threads=threads)
    for key in ("positions", "uvs", "indices"):
        np.testing.assert_array_equal(split[key], whole[key], err_msg=key)
    assert split["normals"] is None and whole["normals"] is None
    bad = text.replace(b"v 390 ", b"v 390 x ", 1)
    errors = [_native.parse_obj(bad, threads=t) for t in (1, threads)]
    assert errors[0] == errors[1] and "is not a number" in errors[0]["error"]
    assert errors[0]["line"] == bad[: bad.index(b"v 390 ")].count(b"\n") + 1
    far = text + b"f 1/1 2/2 -2000/1\n"
    errors = [_native.parse_obj(far, threads=t) for t in (1, threads)]
    assert errors[0] == errors[1] and "(400 before this face)" in errors[0]["error"]

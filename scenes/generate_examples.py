"""Regenerate the mesh files of the example scenes (the .xml scene files are written by hand).

    python scenes/generate_examples.py

Writes, each scene in its own folder so it is self-contained:
  cornell-box/cornell-box.msh                 the room and both blocks (.msh, several meshes)
  cornell-box-mirror-glass/*.obj, sphere.ply  the room as OBJ quads, a binary PLY unit sphere
  depth-of-field/ground.ply, sphere.bmsh,     an ASCII PLY quad, a .bmsh unit sphere with
  depth-of-field/light.bmsh                   normals and uvs, a .bmsh area light

The Cornell box is the Cornell University Program of Computer Graphics measurement data
(https://www.graphics.cornell.edu/online/box/data.html), converted from millimetres to metres.
Its frame is y up; the camera looks along +z.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "python"))  # run from a checkout without installing

from fiiray.meshio import MeshData, write_bmsh, write_msh, write_ply  # noqa: E402
from fiiray.meshio.polygons import fan_triangulate  # noqa: E402

MM = 0.001

# Cornell box data, millimetres. Each quad is listed as in the data set; orient() fixes the
# winding so normals face into the room (walls) or out of the blocks.
FLOOR = [[552.8, 0, 0], [0, 0, 0], [0, 0, 559.2], [549.6, 0, 559.2]]
# The light sits 0.8 mm under the ceiling: coplanar with it, the two would flicker.
LIGHT = [[343.0, 548.0, 227.0], [343.0, 548.0, 332.0], [213.0, 548.0, 332.0], [213.0, 548.0, 227.0]]
CEILING = [[556.0, 548.8, 0], [556.0, 548.8, 559.2], [0, 548.8, 559.2], [0, 548.8, 0]]
BACK_WALL = [[549.6, 0, 559.2], [0, 0, 559.2], [0, 548.8, 559.2], [556.0, 548.8, 559.2]]
GREEN_WALL = [[0, 0, 559.2], [0, 0, 0], [0, 548.8, 0], [0, 548.8, 559.2]]
RED_WALL = [[552.8, 0, 0], [549.6, 0, 559.2], [556.0, 548.8, 559.2], [556.0, 548.8, 0]]
SHORT_BLOCK_TOP = [
    [130.0, 165.0, 65.0],
    [82.0, 165.0, 225.0],
    [240.0, 165.0, 272.0],
    [290.0, 165.0, 114.0],
]
TALL_BLOCK_TOP = [
    [423.0, 330.0, 247.0],
    [265.0, 330.0, 296.0],
    [314.0, 330.0, 456.0],
    [472.0, 330.0, 406.0],
]
ROOM_CENTRE = np.array([278.0, 274.4, 279.6])


def orient(quads: list[np.ndarray], inside: np.ndarray, outward: bool) -> list[np.ndarray]:
    """Reverse quads whose normal does not point away from (outward) or towards ``inside``."""
    result = []
    for quad in quads:
        normal = np.cross(quad[1] - quad[0], quad[2] - quad[0])
        away = float(np.dot(normal, quad.mean(axis=0) - inside)) > 0
        result.append(quad if away == outward else quad[::-1])
    return result


def block(top: list[list[float]]) -> list[np.ndarray]:
    """The top and four sides of a block standing on the floor (its bottom is never seen)."""
    top_ = np.array(top, dtype=np.float64)
    bottom = top_.copy()
    bottom[:, 1] = 0.0
    sides = [
        np.array([top_[i], top_[(i + 1) % 4], bottom[(i + 1) % 4], bottom[i]]) for i in range(4)
    ]
    centre = np.vstack([top_, bottom]).mean(axis=0)
    return orient([top_, *sides], centre, outward=True)


def wall(quad: list[list[float]]) -> list[np.ndarray]:
    return orient([np.array(quad, dtype=np.float64)], ROOM_CENTRE, outward=False)


def quads_mesh(quads: list[np.ndarray], name: str, material: str | None = None) -> MeshData:
    """Quads (millimetres) as a triangle mesh in metres, 4 vertices per quad, fans kept."""
    positions = np.vstack(quads) * MM
    triangles = fan_triangulate(np.arange(positions.shape[0]), np.full(len(quads), 4))
    return MeshData(positions, triangles, name=name, material=material)


def write_quads_obj(path: Path, quads: list[np.ndarray], comment: str) -> None:
    """An OBJ of quad faces (polygons, which the reader fans), in metres."""
    lines = [f"# {comment}\n", f"o {path.stem}\n"]
    for quad in quads:
        lines += [f"v {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in quad * MM]
    for first in range(1, 4 * len(quads) + 1, 4):
        lines.append(f"f {first} {first + 1} {first + 2} {first + 3}\n")
    path.write_text("".join(lines), encoding="utf-8")


def uv_sphere(radius: float, rings: int, segments: int) -> MeshData:
    """A sphere around the origin with normals and uvs; poles have one vertex per segment so
    the uv seam is clean and no triangle is degenerate."""
    theta = np.linspace(0.0, np.pi, rings + 1)[1:-1]  # latitude rings without the poles
    phi = np.linspace(0.0, 2.0 * np.pi, segments + 1)  # the seam column is duplicated
    t, p = np.meshgrid(theta, phi, indexing="ij")
    ring = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], axis=-1)
    ring_uv = np.stack([p / (2 * np.pi), 1.0 - t / np.pi], axis=-1)
    pole_u = (np.arange(segments) + 0.5) / segments
    normals = np.vstack(
        [
            np.tile([0.0, 0.0, 1.0], (segments, 1)),
            ring.reshape(-1, 3),
            np.tile([0.0, 0.0, -1.0], (segments, 1)),
        ]
    )
    uvs = np.vstack(
        [
            np.column_stack([pole_u, np.ones(segments)]),
            ring_uv.reshape(-1, 2),
            np.column_stack([pole_u, np.zeros(segments)]),
        ]
    )
    columns = segments + 1
    first_ring = segments
    last_ring = first_ring + (rings - 2) * columns
    south = last_ring + columns
    j = np.arange(segments)
    north_fan = np.column_stack([j, first_ring + j, first_ring + j + 1])
    south_fan = np.column_stack([south + j, last_ring + j + 1, last_ring + j])
    r, c = np.meshgrid(np.arange(rings - 2), j, indexing="ij")
    a = (first_ring + r * columns + c).ravel()
    b, d = a + columns, a + 1
    quads = np.vstack([np.column_stack([a, b, b + 1]), np.column_stack([a, b + 1, d])])
    # Counter-clockwise seen from outside (tests/test_scene_loader.py checks the normals).
    indices = np.vstack([north_fan, quads, south_fan])
    return MeshData(normals * radius, indices, normals=normals, uvs=uvs, name="sphere")


def cornell_box() -> None:
    folder = HERE / "cornell-box"
    folder.mkdir(exist_ok=True)
    meshes = [
        quads_mesh(wall(FLOOR) + wall(CEILING) + wall(BACK_WALL), "walls", "white"),
        quads_mesh(wall(RED_WALL), "redWall", "red"),
        quads_mesh(wall(GREEN_WALL), "greenWall", "green"),
        quads_mesh(block(SHORT_BLOCK_TOP), "shortBlock", "white"),
        quads_mesh(block(TALL_BLOCK_TOP), "tallBlock", "white"),
        # The light faces down into the room: its normal must point at -y.
        quads_mesh(orient([np.array(LIGHT)], ROOM_CENTRE, outward=False), "light", "light"),
    ]
    write_msh(folder / "cornell-box.msh", meshes)


def cornell_box_mirror_glass() -> None:
    folder = HERE / "cornell-box-mirror-glass"
    folder.mkdir(exist_ok=True)
    source = "Cornell box data, metres"
    write_quads_obj(folder / "walls.obj", wall(FLOOR) + wall(CEILING) + wall(BACK_WALL), source)
    write_quads_obj(folder / "red-wall.obj", wall(RED_WALL), source)
    write_quads_obj(folder / "green-wall.obj", wall(GREEN_WALL), source)
    write_quads_obj(folder / "light.obj", orient([np.array(LIGHT)], ROOM_CENTRE, False), source)
    # One unit sphere; the scene file places it twice (mirror and glass) by transforms.
    write_ply(folder / "sphere.ply", uv_sphere(1.0, 32, 64), binary=True)


def depth_of_field() -> None:
    folder = HERE / "depth-of-field"
    folder.mkdir(exist_ok=True)
    write_bmsh(folder / "sphere.bmsh", uv_sphere(1.0, 24, 48))
    half = 20.0
    ground = MeshData(
        [[-half, -half, 0.0], [half, -half, 0.0], [half, half, 0.0], [-half, half, 0.0]],
        np.empty((0, 3), dtype=np.uint32),
        name="ground",
    )
    # The ground is one quad face (a polygon in the PLY, fanned on reading), written by hand
    # because write_ply only writes triangles.
    header = (
        "ply\nformat ascii 1.0\ncomment ground plane, z = 0\nelement vertex 4\n"
        "property float x\nproperty float y\nproperty float z\n"
        "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
    )
    rows = "".join(f"{x:g} {y:g} {z:g}\n" for x, y, z in ground.positions)
    (folder / "ground.ply").write_text(header + rows + "4 0 1 2 3\n", encoding="ascii")
    # A 2 m x 2 m light facing down (-z), placed by the scene file.
    light = quads_mesh(
        [
            np.array(
                [
                    [-1000.0, -1000.0, 0.0],
                    [-1000.0, 1000.0, 0.0],
                    [1000.0, 1000.0, 0.0],
                    [1000.0, -1000.0, 0.0],
                ]
            )
        ],
        "light",
    )
    write_bmsh(folder / "light.bmsh", light)


def main() -> None:
    cornell_box()
    cornell_box_mirror_glass()
    depth_of_field()


if __name__ == "__main__":
    main()

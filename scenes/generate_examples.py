"""Regenerate the mesh files of the example scenes (the .xml scene files are written by hand).

    .venv/bin/python scenes/generate_examples.py    # with fiiray installed (scripts/test.sh)

Writes, each scene in its own folder so it is self-contained:
  cornell-box/cornell-box.msh                 the room and both blocks (.msh, several meshes)
  cornell-box-mirror-glass/*.obj, sphere.ply  the room as OBJ quads, a binary PLY unit sphere
  depth-of-field/ground.ply, sphere.bmsh,     an ASCII PLY quad, a .bmsh unit sphere with
  depth-of-field/light.bmsh                   normals and uvs, a .bmsh area light
  hdri-studio/studio.exr, *.ply               a generated lat-long studio map, floor and sphere
  spot-lights/*.obj, sphere.ply               a stage for spot lamps
  many-lights/many-lights.xml, *.obj          a room under 120 small ceiling panels (the scene
                                              file too: it lists every panel)
  sun-sky/*.obj                               a street of blocks for the physical sky
  textured/*.png, *.ply, studio.exr           tiles (colour, normal and roughness maps) and a
                                              wood texture, generated, under the studio map

The Cornell box is the Cornell University Program of Computer Graphics measurement data
(https://www.graphics.cornell.edu/online/box/data.html), converted from millimetres to metres.
Its frame is y up; the camera looks along +z.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from fiiray.imageio import write_image
from fiiray.meshio import MeshData, write_bmsh, write_msh, write_ply
from fiiray.meshio.polygons import fan_triangulate

HERE = Path(__file__).resolve().parent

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


def box_quads(lo: list[float], hi: list[float], outward: bool) -> list[np.ndarray]:
    """The six faces of an axis-aligned box, in millimetres, facing out (or in, for a room)."""
    (x0, y0, z0), (x1, y1, z1) = (np.array(lo) / MM), (np.array(hi) / MM)
    faces = [
        [[x0, y0, z0], [x1, y0, z0], [x1, y0, z1], [x0, y0, z1]],
        [[x0, y1, z0], [x1, y1, z0], [x1, y1, z1], [x0, y1, z1]],
        [[x0, y0, z0], [x0, y1, z0], [x0, y1, z1], [x0, y0, z1]],
        [[x1, y0, z0], [x1, y1, z0], [x1, y1, z1], [x1, y0, z1]],
        [[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0]],
        [[x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]],
    ]
    centre = (np.array(lo) + np.array(hi)) / 2 / MM
    return orient([np.array(f, dtype=np.float64) for f in faces], centre, outward)


def facing_quad(
    centre: list[float], normal: list[float], width: float, height: float
) -> np.ndarray:
    """A width x height rectangle (metres in, millimetres out) whose front faces `normal`."""
    n = np.array(normal, dtype=np.float64)
    n /= np.linalg.norm(n)
    # The world axis least aligned with the normal: one rule for every quad, so quads of similar
    # normals are oriented alike (the Veach plates all run 4 m along x).
    helper = np.eye(3)[int(np.argmin(np.abs(n)))]
    u = np.cross(helper, n)
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    c = np.array(centre, dtype=np.float64)
    corners = [
        c - u * width / 2 - v * height / 2,
        c + u * width / 2 - v * height / 2,
        c + u * width / 2 + v * height / 2,
        c - u * width / 2 + v * height / 2,
    ]
    quad = np.array(corners) / MM
    return orient([quad], (c - n) / MM, outward=True)[0]


def caustic() -> None:
    """A glass sphere on a diffuse floor under a small, bright light: the caustic below it is
    light -> glass -> glass -> floor, which camera paths find only by chance."""
    folder = HERE / "caustic"
    folder.mkdir(exist_ok=True)
    source = "caustic test scene, metres"
    floor = orient(
        [np.array([[-3, 0, -3], [3, 0, -3], [3, 0, 3], [-3, 0, 3]]) / MM],
        np.array([0, 1, 0]) / MM,
        False,
    )
    back = orient(
        [np.array([[-3, 0, 2], [3, 0, 2], [3, 3, 2], [-3, 3, 2]]) / MM],
        np.array([0, 1, 0]) / MM,
        False,
    )
    write_quads_obj(folder / "floor.obj", floor + back, source)
    write_quads_obj(
        folder / "light.obj", [facing_quad([-1.2, 2.4, 0.0], [0.45, -1, 0], 0.08, 0.08)], source
    )
    write_ply(folder / "sphere.ply", uv_sphere(1.0, 48, 96), binary=True)


def indirect_only() -> None:
    """A room lit only through a narrow gap in a partition: the light is behind it, so every
    path to it from the camera's side passes the gap, and light sampling is always occluded."""
    folder = HERE / "indirect-only"
    folder.mkdir(exist_ok=True)
    source = "indirect-only test scene, metres"
    write_quads_obj(folder / "room.obj", box_quads([-2, 0, -2], [2, 2.5, 2], outward=False), source)
    gap = 0.06
    partition = box_quads([0.9, 0, -2], [1.0, 2.5, -gap / 2], outward=True) + box_quads(
        [0.9, 0, gap / 2], [1.0, 2.5, 2], outward=True
    )
    write_quads_obj(folder / "partition.obj", partition, source)
    write_quads_obj(
        folder / "light.obj", [facing_quad([1.5, 2.49, 0.0], [0, -1, 0], 0.6, 0.6)], source
    )


def veach_mis() -> None:
    """Veach's multiple importance sampling scene: four glossy plates, from rough to sharp,
    reflecting four lights, from large to small (of equal power)."""
    folder = HERE / "veach-mis"
    folder.mkdir(exist_ok=True)
    source = "Veach MIS test scene, metres"
    camera = np.array([0.0, 2.0, 6.0])
    lights_at = [np.array([x, 3.0, -1.5]) for x in (-1.5, -0.5, 0.5, 1.5)]
    light_centre = np.mean(lights_at, axis=0)
    plates = []
    for i, (y, z) in enumerate([(0.3, 1.6), (0.55, 0.8), (0.85, 0.0), (1.2, -0.8)]):
        centre = np.array([0.0, y, z])
        to_camera = camera - centre
        to_lights = light_centre - centre
        normal = to_camera / np.linalg.norm(to_camera) + to_lights / np.linalg.norm(to_lights)
        plates.append(facing_quad(list(centre), list(normal), 0.6, 4.0))
        write_quads_obj(folder / f"plate{i}.obj", [plates[-1]], source)
    for i, (c, size) in enumerate(zip(lights_at, (0.6, 0.2, 0.06, 0.02), strict=True)):
        write_quads_obj(
            folder / f"light{i}.obj",
            [facing_quad(list(c), list(light_centre - c + np.array([0, -1, 2])), size, size)],
            source,
        )
    floor = orient(
        [np.array([[-6, -0.01, -6], [6, -0.01, -6], [6, -0.01, 6], [-6, -0.01, 6]]) / MM],
        np.array([0, 1, 0]) / MM,
        False,
    )
    back = orient(
        [np.array([[-6, -0.01, -3], [6, -0.01, -3], [6, 6, -3], [-6, 6, -3]]) / MM],
        np.array([0, 1, 0]) / MM,
        False,
    )
    write_quads_obj(folder / "backdrop.obj", floor + back, source)


def studio_map(width: int = 512) -> np.ndarray:
    """A lat-long studio environment (z up, Blender's layout): a soft sky gradient over a dim
    floor, a large warm softbox, a small cool rim light and a bright strip, in linear RGB."""
    height = width // 2
    v = (np.arange(height) + 0.5) / height
    u = (np.arange(width) + 0.5) / width
    uu, vv = np.meshgrid(u, v)
    elevation = np.pi * (0.5 - vv)
    sky = np.clip(np.sin(elevation), 0, 1)[..., None]
    rgb = (0.35 + 0.25 * sky) * np.array([0.55, 0.62, 0.75]) * (elevation > 0)[..., None]
    rgb = rgb + (elevation <= 0)[..., None] * np.array([0.09, 0.08, 0.07])

    def patch(u0: float, u1: float, v0: float, v1: float, colour: tuple[float, ...]) -> None:
        inside = (uu > u0) & (uu < u1) & (vv > v0) & (vv < v1)
        rgb[inside] = colour

    patch(0.58, 0.70, 0.18, 0.34, (24.0, 21.0, 17.0))  # key softbox, front right, above
    patch(0.16, 0.19, 0.30, 0.40, (6.0, 8.0, 11.0))  # rim, behind left
    patch(0.30, 0.46, 0.06, 0.09, (9.0, 9.0, 9.0))  # overhead strip
    return rgb.astype(np.float32)


def hdri_studio() -> None:
    """Objects on a floor lit only by an image environment."""
    folder = HERE / "hdri-studio"
    folder.mkdir(exist_ok=True)
    write_image(folder / "studio.exr", studio_map())
    floor = np.array([[-6, -6, 0], [6, -6, 0], [6, 6, 0], [-6, 6, 0]], dtype=np.float64)
    write_ply(folder / "floor.ply", MeshData(floor, [[0, 1, 2], [0, 2, 3]], name="floor"))
    write_ply(folder / "sphere.ply", uv_sphere(1.0, 48, 96), binary=True)


def write_png8(path: Path, values: np.ndarray) -> None:
    """8-bit PNG of `values` in [0, 1] as they are (encode sRGB colours before calling)."""
    pixels = np.round(np.clip(values, 0, 1) * 255).astype(np.uint8)
    if pixels.ndim == 2:
        pixels = pixels[..., None]
    h, w, c = pixels.shape
    out = oiio.ImageOutput.create(str(path))
    out.open(str(path), oiio.ImageSpec(w, h, c, oiio.UINT8))
    out.write_image(pixels)
    out.close()


def srgb_encode(linear: np.ndarray) -> np.ndarray:
    return np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1 / 2.4) - 0.055)


def tile_maps(side: int = 512, tiles: int = 8) -> tuple[np.ndarray, ...]:
    """Colour (sRGB), tangent-space normal and roughness maps of square tiles with grout."""
    rng = np.random.default_rng(11)
    y, x = (np.indices((side, side)) + 0.5) / side * tiles
    fx, fy = x - np.floor(x), y - np.floor(y)
    ix, iy = np.floor(x).astype(int), np.floor(y).astype(int)
    # Height: 1 on a tile, falling over a bevel to 0 in the grout (Chebyshev distance to edge).
    edge = np.minimum(np.minimum(fx, 1 - fx), np.minimum(fy, 1 - fy))
    height = np.clip((edge - 0.03) / 0.05, 0, 1)
    shade = rng.uniform(0.75, 1.0, (tiles, tiles))[iy, ix]
    tile_colour = np.array([0.62, 0.56, 0.48]) * shade[..., None]
    colour = np.where(height[..., None] > 0, tile_colour, np.array([0.08, 0.08, 0.08]))
    # Normals from the height's slope; rows run down the image, v up: dh/dv = -dh/drow.
    dh_dx = np.gradient(height, axis=1) * side / tiles * 0.05
    dh_dy = -np.gradient(height, axis=0) * side / tiles * 0.05
    n = np.stack([-dh_dx, -dh_dy, np.ones_like(height)], axis=-1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    roughness = np.where(height > 0, rng.uniform(0.15, 0.35, (tiles, tiles))[iy, ix], 0.8)
    return srgb_encode(colour), 0.5 * (n + 1), roughness


def wood_map(side: int = 512) -> np.ndarray:
    """sRGB wood-like rings: distance from an off-centre axis, perturbed, in two browns."""
    y, x = (np.indices((side, side)) + 0.5) / side
    r = np.hypot(x - 0.3, 0.6 * (y - 1.4)) * 40 + 2 * np.sin(8 * y + 3 * x)
    ring = 0.5 + 0.5 * np.sin(r) ** 3
    colour = (1 - ring)[..., None] * np.array([0.36, 0.2, 0.09]) + ring[..., None] * np.array(
        [0.6, 0.38, 0.2]
    )
    return srgb_encode(colour)


def textured() -> None:
    """Tiles with normal and roughness maps, a wooden sphere, a rough gold and a rough glass
    sphere under the studio map."""
    folder = HERE / "textured"
    folder.mkdir(exist_ok=True)
    colour, normal, roughness = tile_maps()
    write_png8(folder / "tiles.png", colour)
    write_png8(folder / "tiles-normal.png", normal)
    write_png8(folder / "tiles-roughness.png", roughness)
    write_png8(folder / "wood.png", wood_map())
    write_image(folder / "studio.exr", studio_map())
    floor = np.array([[-6, -6, 0], [6, -6, 0], [6, 6, 0], [-6, 6, 0]], dtype=np.float64)
    uvs = np.array([[0, 0], [3, 0], [3, 3], [0, 3]], dtype=np.float64)
    write_ply(folder / "floor.ply", MeshData(floor, [[0, 1, 2], [0, 2, 3]], uvs=uvs, name="floor"))
    write_ply(folder / "sphere.ply", uv_sphere(1.0, 48, 96), binary=True)


def spot_lights() -> None:
    """A stage (floor and back wall) with a sphere and a block for spot lamps to pick out."""
    folder = HERE / "spot-lights"
    folder.mkdir(exist_ok=True)
    source = "spot light stage, metres, z up"
    stage = [
        np.array([[-4, -3, 0], [4, -3, 0], [4, 3, 0], [-4, 3, 0]]) / MM,
        np.array([[-4, 3, 0], [4, 3, 0], [4, 3, 4], [-4, 3, 4]]) / MM,
    ]
    write_quads_obj(folder / "stage.obj", orient(stage, np.array([0, 0, 2]) / MM, False), source)
    write_quads_obj(folder / "block.obj", box_quads([0.6, -0.2, 0], [1.6, 0.8, 1.0], True), source)
    write_ply(folder / "sphere.ply", uv_sphere(1.0, 48, 96), binary=True)


def sun_sky() -> None:
    """A small street of blocks on open ground, for the physical sky and its sun."""
    folder = HERE / "sun-sky"
    folder.mkdir(exist_ok=True)
    source = "sun and sky exterior, metres, z up"
    ground = orient(
        [np.array([[-60, -60, 0], [60, -60, 0], [60, 60, 0], [-60, 60, 0]]) / MM],
        np.array([0, 0, 1]) / MM,
        True,
    )
    write_quads_obj(folder / "ground.obj", ground, source)
    rng = np.random.default_rng(3)
    blocks: list[np.ndarray] = []
    for side in (-1, 1):
        for k in range(6):
            x0 = -14 + 5 * k
            depth, height = rng.uniform(3, 5), rng.uniform(3, 12)
            y0 = side * 4 if side > 0 else -4 - depth
            blocks += box_quads([x0, y0, 0], [x0 + 4, y0 + depth, height], True)
    write_quads_obj(folder / "blocks.obj", blocks, source)


def many_lights(columns: int = 12, rows: int = 10) -> None:
    """A closed room under a grid of small coloured ceiling panels, each its own light: the
    scene light selection is measured on."""
    folder = HERE / "many-lights"
    folder.mkdir(exist_ok=True)
    source = "many-lights room, metres, z up"
    write_quads_obj(folder / "room.obj", box_quads([-6, -5, 0], [6, 5, 3], outward=False), source)
    write_quads_obj(
        folder / "blocks.obj",
        box_quads([-2, -1, 0], [-0.5, 0.5, 1.2], True)
        + box_quads([1.5, -2, 0], [2.5, -1, 2.2], True),
        source,
    )
    write_quads_obj(folder / "panel.obj", [facing_quad([0, 0, 0], [0, 0, -1], 0.25, 0.25)], source)
    rng = np.random.default_rng(7)
    materials, objects = [], []
    for k in range(columns * rows):
        x = -6 + 12 * (k % columns + 0.5) / columns
        y = -5 + 10 * (k // columns + 0.5) / rows
        r, g, b = rng.uniform(0.2, 1.0, 3) * 10
        radiance = f'<radiance r="{r:.2f}" g="{g:.2f}" b="{b:.2f}"/>'
        materials.append(f'    <mat type="emitter" name="panel{k}">{radiance}</mat>')
        objects.append(
            f'    <obj name="panel{k}"><translate x="{x:.3f}" y="{y:.3f}" z="2.99"/>'
            f'<prim name="panel" material="panel{k}"/></obj>'
        )
    text = f"""<?xml version="1.0" encoding="utf-8"?>
<!--
  A room lit by {columns * rows} small ceiling panels of different colours, each an area light:
  the scene the light BVH is measured on (the lights benchmark of bench/). Written by
  scenes/generate_examples.py; z up, metres.
-->
<scene version="2">
  <mesh name="room" path="room.obj" material="wall"/>
  <mesh name="blocks" path="blocks.obj" material="block"/>
  <mesh name="panel" path="panel.obj"/>
  <renderSettings>
    <imageWidth>480</imageWidth>
    <imageHeight>360</imageHeight>
    <spp>64</spp>
    <maxDepth>6</maxDepth>
    <integrator>path</integrator>
    <filter type="gaussian"/>
  </renderSettings>
  <camera>
    <pos x="0" y="-4.8" z="1.6"/>
    <lookAt x="0" y="0" z="1.2"/>
    <up x="0" y="0" z="1"/>
    <angle>65</angle>
  </camera>
  <materials>
    <mat type="diffuse" name="wall"><color r="0.7" g="0.7" b="0.68"/></mat>
    <mat type="phong" name="block">
      <color r="0.5" g="0.3" b="0.2"/><specularColor r="0.3" g="0.3" b="0.3"/>
      <exponent>40</exponent>
    </mat>
{chr(10).join(materials)}
  </materials>
  <objects>
    <obj name="room"><prim name="room"/></obj>
    <obj name="blocks"><prim name="blocks"/></obj>
{chr(10).join(objects)}
  </objects>
</scene>
"""
    (folder / "many-lights.xml").write_text(text, encoding="utf-8")


def main() -> None:
    cornell_box()
    cornell_box_mirror_glass()
    depth_of_field()
    caustic()
    indirect_only()
    veach_mis()
    hdri_studio()
    spot_lights()
    many_lights()
    sun_sky()
    textured()


if __name__ == "__main__":
    main()

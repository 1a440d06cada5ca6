"""Mitsuba's analytic shapes as triangle meshes, in their object space, with exact normals and
Mitsuba's texture coordinates.

uvs are given in fiiRay's convention ((0, 0) = the image's bottom-left): Mitsuba's bitmap puts
(0, 0) at the top-left, so each shape's Mitsuba (u, v) becomes (u, 1 - v) and a texture lands
where Mitsuba puts it.

- ``rectangle``: the square [-1, 1]^2 at z = 0 facing +z, two triangles (exact);
  Mitsuba's uv = ((x + 1) / 2, (y + 1) / 2).
- ``cube``: [-1, 1]^3, four vertices per face with the face's normal and Mitsuba's per-face uvs
  (exact).
- ``sphere``: unit sphere, a latitude-longitude grid of ``SPHERE_SEGMENTS`` x
  ``SPHERE_SEGMENTS / 2`` quads, vertex normals exactly radial; Mitsuba's uv = (phi / 2pi,
  theta / pi) with phi = atan2(y, x) in [0, 2pi) and theta measured from +z. The flat facets lie
  inside the sphere by at most 1 - cos(pi / SPHERE_SEGMENTS) of the radius (1.3e-4 at 192).
- ``cylinder``: the open unit cylinder from z = 0 to z = 1, ``SPHERE_SEGMENTS`` sides, radial
  normals; Mitsuba's uv = (phi / 2pi, z).
- ``disk``: the unit disk at z = 0 facing +z, ``DISK_RINGS`` rings of ``SPHERE_SEGMENTS``
  segments; Mitsuba's uv = (r, phi / 2pi).
"""

from __future__ import annotations

import math

import numpy as np

from fiiray.meshio import MeshData

__all__ = ["DISK_RINGS", "SPHERE_SEGMENTS", "cube", "cylinder", "disk", "rectangle", "sphere"]

SPHERE_SEGMENTS = 192
DISK_RINGS = 24


def _fiiray_uv(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.stack([u, 1.0 - v], axis=-1)


def rectangle() -> MeshData:
    positions = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], dtype=np.float64)
    uv = _fiiray_uv((positions[:, 0] + 1) / 2, (positions[:, 1] + 1) / 2)
    normals = np.tile([0.0, 0.0, 1.0], (4, 1))
    return MeshData(positions, [[0, 1, 2], [0, 2, 3]], normals, uv, name="rectangle")


# Each face's corners in the order Mitsuba's cube lists them; their Mitsuba uvs are (0, 1),
# (1, 1), (1, 0), (0, 0) and the triangles (0, 1, 2), (3, 0, 2).
_CUBE_FACES = (
    ((0, -1, 0), ((1, -1, -1), (1, -1, 1), (-1, -1, 1), (-1, -1, -1))),
    ((0, 1, 0), ((1, 1, -1), (-1, 1, -1), (-1, 1, 1), (1, 1, 1))),
    ((1, 0, 0), ((1, -1, -1), (1, 1, -1), (1, 1, 1), (1, -1, 1))),
    ((0, 0, 1), ((1, -1, 1), (1, 1, 1), (-1, 1, 1), (-1, -1, 1))),
    ((-1, 0, 0), ((-1, -1, 1), (-1, 1, 1), (-1, 1, -1), (-1, -1, -1))),
    ((0, 0, -1), ((1, 1, -1), (1, -1, -1), (-1, -1, -1), (-1, 1, -1))),
)


def cube() -> MeshData:
    positions, normals, uvs, triangles = [], [], [], []
    corner_uv = np.array([[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]])
    for face, (normal, corners) in enumerate(_CUBE_FACES):
        positions.extend(corners)
        normals.extend([normal] * 4)
        uvs.extend(_fiiray_uv(corner_uv[:, 0], corner_uv[:, 1]))
        base = 4 * face
        triangles.extend([[base, base + 1, base + 2], [base + 3, base, base + 2]])
    return MeshData(np.array(positions), triangles, np.array(normals), np.array(uvs), name="cube")


def _grid(columns: int, rows: int) -> np.ndarray:
    """Two counter-clockwise triangles per cell of a (rows + 1) x (columns + 1) vertex grid,
    with u along columns and v along rows."""
    i, j = np.meshgrid(np.arange(rows), np.arange(columns), indexing="ij")
    a = i * (columns + 1) + j
    b, c, d = a + 1, a + columns + 2, a + columns + 1
    return np.concatenate(
        [np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)]
    )


def _circle(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """cos and sin of 2 pi u, exactly (1, 0) at u = 0 and u = 1 so the seam closes."""
    phi = 2 * math.pi * u
    c, s = np.cos(phi), np.sin(phi)
    seam = (u == 0.0) | (u == 1.0)
    return np.where(seam, 1.0, c), np.where(seam, 0.0, s)


def _without_degenerate(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    a, b, c = (positions[triangles[:, k]] for k in range(3))
    area = np.linalg.norm(np.cross(b - a, c - a), axis=1)
    return np.ascontiguousarray(triangles[area > 1e-12])


def sphere(segments: int = SPHERE_SEGMENTS) -> MeshData:
    rows = segments // 2
    u = np.linspace(0.0, 1.0, segments + 1)
    v = np.linspace(0.0, 1.0, rows + 1)  # Mitsuba's v: theta / pi, 0 at +z
    vv, uu = np.meshgrid(v, u, indexing="ij")
    cos_phi, sin_phi = _circle(uu)
    theta = math.pi * vv
    sin_theta = np.where((vv == 0.0) | (vv == 1.0), 0.0, np.sin(theta))
    cos_theta = np.where(vv == 0.0, 1.0, np.where(vv == 1.0, -1.0, np.cos(theta)))
    positions = np.stack([sin_theta * cos_phi, sin_theta * sin_phi, cos_theta], -1).reshape(-1, 3)
    # Rows go from +z down: the grid's triangles are clockwise seen from outside; flip them.
    # The cells at the poles have two corners at the pole; their zero-area halves are dropped.
    triangles = _without_degenerate(positions, _grid(segments, rows)[:, ::-1])
    return MeshData(
        positions,
        np.ascontiguousarray(triangles),
        positions.copy(),
        _fiiray_uv(uu.ravel(), vv.ravel()),
        name="sphere",
    )


def cylinder(segments: int = SPHERE_SEGMENTS) -> MeshData:
    u = np.linspace(0.0, 1.0, segments + 1)
    z = np.array([0.0, 1.0])
    zz, uu = np.meshgrid(z, u, indexing="ij")
    cos_phi, sin_phi = _circle(uu)
    positions = np.stack([cos_phi, sin_phi, zz], -1).reshape(-1, 3)
    normals = np.stack([cos_phi, sin_phi, np.zeros_like(zz)], -1).reshape(-1, 3)
    return MeshData(
        positions, _grid(segments, 1), normals, _fiiray_uv(uu.ravel(), zz.ravel()), name="cylinder"
    )


def disk(segments: int = SPHERE_SEGMENTS, rings: int = DISK_RINGS) -> MeshData:
    u = np.linspace(0.0, 1.0, segments + 1)  # phi / 2pi: Mitsuba's v
    r = np.linspace(0.0, 1.0, rings + 1)
    rr, uu = np.meshgrid(r, u, indexing="ij")
    cos_phi, sin_phi = _circle(uu)
    positions = np.stack([rr * cos_phi, rr * sin_phi, np.zeros_like(rr)], -1).reshape(-1, 3)
    normals = np.tile([0.0, 0.0, 1.0], (positions.shape[0], 1))
    # The centre row's cells have two coincident corners; drop their zero-area triangles.
    triangles = _without_degenerate(positions, _grid(segments, rings))
    # Oriented so the normal is +z.
    a, b, c = (positions[triangles[:, k]] for k in range(3))
    if np.cross(b - a, c - a)[0, 2] < 0:
        triangles = triangles[:, ::-1]
    return MeshData(
        positions,
        np.ascontiguousarray(triangles),
        normals,
        _fiiray_uv(rr.ravel(), uu.ravel()),
        name="disk",
    )

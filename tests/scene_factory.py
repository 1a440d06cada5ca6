"""Programmatic native scenes for the robustness tests: meshes from numpy, transforms, rendering.

Everything goes straight through `fiiray._native.SceneBuilder`, so these tests exercise the
native core without the scene-file loader in between.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fiiray import _native

Mesh = tuple[np.ndarray, np.ndarray, np.ndarray | None]  # positions, indices, normals
Material = tuple[str, dict[str, Any]]
Camera = tuple[str, dict[str, Any]]

# ----------------------------------------------------------------------------------------------
# Meshes


def icosphere(subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    """Closed unit icosphere, float64 positions, outward (counter-clockwise) winding.

    Vertices are shared between neighbouring triangles (midpoints are deduplicated), so the mesh
    is closed: every edge belongs to exactly two triangles, which is what watertightness needs.
    """
    phi = (1 + 5**0.5) / 2
    verts = [
        (-1, phi, 0), (1, phi, 0), (-1, -phi, 0), (1, -phi, 0),
        (0, -1, phi), (0, 1, phi), (0, -1, -phi), (0, 1, -phi),
        (phi, 0, -1), (phi, 0, 1), (-phi, 0, -1), (-phi, 0, 1),
    ]  # fmt: skip
    faces = [
        (0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11),
        (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6), (7, 1, 8),
        (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9),
        (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1),
    ]  # fmt: skip
    positions = [np.array(v, float) / np.linalg.norm(v) for v in verts]
    for _ in range(subdivisions):
        cache: dict[tuple[int, int], int] = {}

        def midpoint(i: int, j: int, cache: dict[tuple[int, int], int] = cache) -> int:
            key = (min(i, j), max(i, j))
            if key not in cache:
                m = positions[i] + positions[j]
                positions.append(m / np.linalg.norm(m))
                cache[key] = len(positions) - 1
            return cache[key]

        new_faces = []
        for a, b, c in faces:
            ab, bc, ca = midpoint(a, b), midpoint(b, c), midpoint(c, a)
            new_faces += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = new_faces
    return np.array(positions), np.array(faces, dtype=np.uint32)


def jittered_sphere(
    subdivisions: int = 4, jitter: float = 0.03, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """Icosphere whose vertices are moved radially by up to +-jitter (relative), float64.

    The jitter breaks the symmetry of the icosphere, so edges and vertices sit at arbitrary
    floating-point positions instead of the special ones (zeros, mirror images) of the exact
    construction. Radii stay within [1 - jitter, 1 + jitter]; a subdivision-4 sphere has 5120
    triangles.
    """
    positions, indices = icosphere(subdivisions)
    rng = np.random.default_rng(seed)
    radii = 1 + rng.uniform(-jitter, jitter, len(positions))
    return positions * radii[:, None], indices


def box(
    lo: Sequence[float] = (-1, -1, -1), hi: Sequence[float] = (1, 1, 1), *, inward: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Closed axis-aligned box with 8 shared vertices and 12 triangles, float64 positions.

    Outward winding by default; inward=True makes the normals face the inside (a room).
    """
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    positions = np.array(
        [[x, y, z] for z in (z0, z1) for y in (y0, y1) for x in (x0, x1)], dtype=float
    )
    # Quads counter-clockwise seen from outside.
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    tris = [(a, b, c) for a, b, c, _ in quads] + [(a, c, d) for a, _, c, d in quads]
    indices = np.array(tris, dtype=np.uint32)
    return positions, indices[:, ::-1].copy() if inward else indices


def quad(corners: Sequence[Sequence[float]]) -> tuple[np.ndarray, np.ndarray]:
    """Two triangles (0, 1, 2), (0, 2, 3); the normal follows the corners' winding."""
    return np.asarray(corners, dtype=float), np.array([[0, 1, 2], [0, 2, 3]], dtype=np.uint32)


def triangle_soup(
    count: int, size: float, seed: int, extent: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """`count` independent random triangles of edge length ~`size` in [-extent, extent]^3."""
    rng = np.random.default_rng(seed)
    centres = rng.uniform(-extent, extent, (count, 1, 3))
    tris = centres + rng.normal(0, size, (count, 3, 3))
    return tris.reshape(-1, 3), np.arange(3 * count, dtype=np.uint32).reshape(-1, 3)


def vertex_normals(positions: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals (float64)."""
    tri = positions[indices]
    face = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normals = np.zeros_like(positions, dtype=float)
    for k in range(3):
        np.add.at(normals, indices[:, k], face)
    return normals / np.linalg.norm(normals, axis=1, keepdims=True)


# ----------------------------------------------------------------------------------------------
# Transforms (4x4, column vectors: p' = M p)


def translate(t: Sequence[float]) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = t
    return m


def scale(s: float | Sequence[float]) -> np.ndarray:
    return np.diag([*np.broadcast_to(np.asarray(s, float), 3), 1.0])


def rotate(axis: Sequence[float], degrees: float) -> np.ndarray:
    """Rotation about `axis` by `degrees` (right hand), Rodrigues' formula."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    th = np.radians(degrees)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    m = np.eye(4)
    m[:3, :3] = np.eye(3) + np.sin(th) * k + (1 - np.cos(th)) * (k @ k)
    return m


def compose(*transforms: np.ndarray) -> np.ndarray:
    """compose(A, B, C) = A @ B @ C: C is applied first."""
    out = np.eye(4)
    for t in transforms:
        out = out @ t
    return out


def apply(m: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Applies a 4x4 affine transform to (N, 3) points in float64."""
    return np.asarray(points, float) @ m[:3, :3].T + m[:3, 3]


# ----------------------------------------------------------------------------------------------
# Scenes


@dataclass
class BuiltScene:
    scene: Any  # fiiray._native.Scene
    builder: Any  # fiiray._native.SceneBuilder (mesh_dropped)
    mesh_ids: list[int] = field(default_factory=list)
    material_ids: list[int] = field(default_factory=list)


def make_scene(
    meshes: Sequence[Mesh | tuple[np.ndarray, np.ndarray]] = (),
    instances: Sequence[tuple[int, np.ndarray, int]] = (),
    materials: Sequence[Material] = (("diffuse", {}),),
    camera: Camera | None = None,
    environment: Sequence[float] | None = None,
    threads: int = 0,
) -> BuiltScene:
    """Builds a native scene.

    meshes: (positions, indices[, normals]); positions are cast to float32 here, so callers can
    compute them in float64. instances: (mesh index, 4x4 transform, material index), indices into
    the `meshes` and `materials` lists (material ids equal list positions, so "mix" parameters
    a/b may name earlier entries of `materials`). camera: (type, params), default a pinhole at
    (0, 0, 5) looking at the origin.
    """
    b = _native.SceneBuilder()
    mesh_ids = []
    for mesh in meshes:
        positions, indices = mesh[0], mesh[1]
        normals = mesh[2] if len(mesh) > 2 else None
        mesh_ids.append(
            b.add_mesh(
                np.asarray(positions, np.float32),
                np.asarray(indices, np.uint32),
                None if normals is None else np.asarray(normals, np.float32),
            )
        )
    material_ids = [b.add_material(kind, dict(params)) for kind, params in materials]
    for mesh, transform, material in instances:
        b.add_instance(mesh_ids[mesh], np.asarray(transform, np.float64), material_ids[material])
    kind, params = camera or ("pinhole", {"pos": (0, 0, 5), "lookAt": (0, 0, 0), "up": (0, 1, 0)})
    b.set_camera(kind, dict(params))
    if environment is not None:
        b.set_environment(tuple(float(c) for c in environment))
    return BuiltScene(b.build(threads), b, mesh_ids, material_ids)


@dataclass
class Render:
    image: np.ndarray  # (h, w, 3) radiance / weight
    variance: np.ndarray  # (h, w, 3) per-sample variance estimate of each pixel
    spp: int
    nonfinite: int
    raw: dict[str, Any]

    def mean_and_error(self) -> tuple[float, float]:
        """Image mean and its standard error, treating pixels as independent estimates."""
        n = self.image[..., 0].size * self.spp
        return float(self.image.mean()), float(np.sqrt(self.variance.mean() / n))


def render(
    scene: Any,
    width: int,
    height: int,
    spp: int,
    *,
    integrator: str = "path",
    max_depth: int = 8,
    seed: int = 1,
    threads: int = 0,
) -> Render:
    """Whole-frame render with a box filter (so each pixel is a plain sample mean)."""
    settings = {
        "width": width,
        "height": height,
        "max_depth": max_depth,
        "integrator": integrator,
        "filter": "box",
    }
    raw = _native.render_chunk(scene, settings, (0, 0, width, height), (0, spp), seed, threads)
    w = raw["weight"][..., None]
    image = raw["radiance"] / w
    variance = np.maximum(raw["radiance_sq"] / w - image**2, 0.0)
    return Render(image, variance, spp, int(raw["nonfinite_samples"]), raw)

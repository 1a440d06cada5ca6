"""Test meshes for the ray and build benchmarks, generated so the runs need no asset files.

Three shapes cover the cases a BVH meets: a closed smooth surface (sphere), a large open
height field with uneven triangle density along the view (terrain), and heavily overlapping
random triangles (soup), the worst case for spatial splits and traversal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class Mesh:
    name: str
    positions: np.ndarray  # float32 (V, 3)
    indices: np.ndarray  # uint32 (T, 3)

    @property
    def triangles(self) -> int:
        return int(self.indices.shape[0])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.positions.min(axis=0), self.positions.max(axis=0)


def _label(kind: str, triangles: int) -> str:
    if triangles >= 1_000_000:
        return f"{kind} {triangles / 1e6:.1f}M"
    return f"{kind} {triangles // 1000}k"


def sphere(target_triangles: int) -> Mesh:
    """UV sphere of radius 1: `stacks` rings of 2*stacks segments, capped by triangle fans."""
    stacks = max(3, round(math.sqrt(target_triangles / 4)))
    segments = 2 * stacks
    theta = np.linspace(0.0, math.pi, stacks + 1)[1:-1]  # interior rings, poles added apart
    phi = np.linspace(0.0, 2 * math.pi, segments, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    ring = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], axis=-1)
    positions = np.concatenate([[[0, 0, 1]], ring.reshape(-1, 3), [[0, 0, -1]]]).astype(np.float32)
    south = len(positions) - 1

    def vid(i: np.ndarray, j: np.ndarray) -> np.ndarray:
        return 1 + i * segments + j % segments

    j = np.arange(segments)
    tris = [np.stack([np.zeros_like(j), vid(0, j), vid(0, j + 1)], axis=1)]
    for i in range(stacks - 2):
        a, b, c, d = vid(i, j), vid(i + 1, j), vid(i + 1, j + 1), vid(i, j + 1)
        tris += [np.stack([a, b, c], axis=1), np.stack([a, c, d], axis=1)]
    last = stacks - 2
    tris.append(np.stack([vid(last, j), np.full_like(j, south), vid(last, j + 1)], axis=1))
    indices = np.concatenate(tris).astype(np.uint32)
    return Mesh(_label("sphere", len(indices)), positions, indices)


def terrain(target_triangles: int, seed: int = 1) -> Mesh:
    """Height field over [-1, 1]^2 in x, y: a few octaves of random sinusoids, z up."""
    k = max(2, round(math.sqrt(target_triangles / 2)) + 1)  # vertices per side
    rng = np.random.default_rng(seed)
    x, y = np.meshgrid(np.linspace(-1, 1, k), np.linspace(-1, 1, k), indexing="xy")
    z = np.zeros_like(x)
    for octave in range(5):
        freq = 2.0**octave * 1.5
        phase = rng.uniform(0, 2 * math.pi, 2)
        z += (
            0.25
            / 2**octave
            * np.sin(freq * x * math.pi + phase[0])
            * np.cos(freq * y * math.pi + phase[1])
        )
    positions = np.stack([x, y, z], axis=-1).reshape(-1, 3).astype(np.float32)
    i, j = np.meshgrid(np.arange(k - 1), np.arange(k - 1), indexing="ij")
    v00 = (i * k + j).ravel()
    v01, v10, v11 = v00 + 1, v00 + k, v00 + k + 1
    indices = np.concatenate(
        [np.stack([v00, v10, v11], axis=1), np.stack([v00, v11, v01], axis=1)]
    ).astype(np.uint32)
    return Mesh(_label("terrain", len(indices)), positions, indices)


def soup(triangles: int, seed: int = 1) -> Mesh:
    """Random triangles in the unit cube, sized so each overlaps a few dozen others."""
    rng = np.random.default_rng(seed)
    # Edge length ~ 3 mean spacings: enough overlap to be hard, not a solid block.
    size = 3.0 / triangles ** (1 / 3)
    centres = rng.uniform(-1, 1, (triangles, 1, 3))
    corners = centres + rng.uniform(-size, size, (triangles, 3, 3))
    positions = corners.reshape(-1, 3).astype(np.float32)
    indices = np.arange(3 * triangles, dtype=np.uint32).reshape(-1, 3)
    return Mesh(_label("soup", triangles), positions, indices)


def generated(sizes: list[int], seed: int = 1) -> list[Mesh]:
    """Sphere, terrain and soup at each size (triangle counts are approximate for the first two)."""
    return [m for n in sizes for m in (sphere(n), terrain(n, seed), soup(n, seed))]


def scene_meshes(scenes_dir: Path, max_triangles: int) -> tuple[list[Mesh], list[str]]:
    """World-space triangles of every scene under `scenes_dir`, one Mesh per scene file.

    Instances are flattened (each placed copy transformed to world space) so both engines get
    identical triangles. Returns (meshes, problems); a scene that cannot be read is reported,
    not fatal.
    """
    from fiiray.scene_loader import parse_scene

    found: list[Mesh] = []
    problems: list[str] = []
    for path in sorted(scenes_dir.glob("*/*.xml")):
        try:
            description = parse_scene(path)
        except ValueError as error:  # SceneError
            problems.append(f"scene {path.name} skipped: {error}")
            continue
        positions, indices, offset = [], [], 0
        counts = [description.meshes[i.mesh].mesh.triangle_count for i in description.instances]
        if sum(counts) > max_triangles:
            problems.append(
                f"scene {path.stem} skipped: {sum(counts):,} triangles once its instances are "
                f"flattened (embreex has no instancing), above this run's {max_triangles:,} limit"
            )
            continue
        for instance in description.instances:
            mesh = description.meshes[instance.mesh].mesh
            m = np.asarray(instance.transform, np.float64)
            positions.append(mesh.positions.astype(np.float64) @ m[:3, :3].T + m[:3, 3])
            indices.append(mesh.indices.astype(np.int64) + offset)
            offset += mesh.vertex_count
        if sum(counts) == 0:
            continue
        found.append(
            Mesh(
                f"scene {path.stem}",
                np.concatenate(positions).astype(np.float32),
                np.concatenate(indices).astype(np.uint32),
            )
        )
    return found, problems

"""Emitters that can light nothing: a one-sided emitter whose every triangle faces away from the
rest of the scene and from the camera, usually a mesh exported with its winding reversed."""

from __future__ import annotations

from collections.abc import Iterator
from itertools import product
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from fiiray.scene_loader import InstanceSpec, SceneDescription


def _world_points(description: SceneDescription, instance: InstanceSpec) -> np.ndarray:
    positions = description.meshes[instance.mesh].mesh.positions.astype(np.float64)
    m = instance.transform
    return positions @ m[:3, :3].T + m[:3, 3]


def _faces_anything(points: np.ndarray, indices: np.ndarray, targets: np.ndarray) -> bool:
    """Whether some triangle has some target point strictly in front of its plane."""
    a, b, c = points[indices[:, 0]], points[indices[:, 1]], points[indices[:, 2]]
    normals = np.cross(b - a, c - a)
    # Largest signed distance (times the doubled area) of any target in front of each triangle.
    ahead = np.einsum("tk,tk->t", normals, -a)[:, None] + normals @ targets.T
    scale = np.linalg.norm(normals, axis=1)[:, None] * (1 + np.abs(targets).max())
    return bool((ahead > 1e-6 * scale).any())


def emitters_facing_away(description: SceneDescription) -> Iterator[tuple[InstanceSpec, str]]:
    """Each instance of a one-sided emitter material facing away from everything, with why."""
    emitting = {
        name
        for name, spec in description.materials.items()
        if spec.type == "emitter" and not spec.params.get("twoSided", False)
    }
    lit = [i for i in description.instances if i.material in emitting]
    if not lit:
        return
    # What light could reach: the corners of every other instance's bounds, and the camera.
    corners = []
    for instance in description.instances:
        if instance.material in emitting:
            continue
        points = _world_points(description, instance)
        if points.size:
            box = np.stack([points.min(axis=0), points.max(axis=0)])
            corners.append(np.array(list(product(*box.T))))
    camera = description.camera.params.get("pos")
    if camera is not None:
        corners.append(np.asarray([camera], dtype=np.float64))
    if not corners:
        return
    targets = np.concatenate(corners)
    for instance in lit:
        indices = description.meshes[instance.mesh].mesh.indices
        points = _world_points(description, instance)
        if indices.size and not _faces_anything(points, indices, targets):
            yield (
                instance,
                (
                    f"the emitter '{instance.material}' on mesh '{instance.mesh}' faces away from "
                    "everything else and from the camera (its front side, given by the triangles' "
                    "winding, looks into empty space), so it lights nothing; reverse the mesh's "
                    "winding (flip its normals) or give the material twoSided"
                ),
            )

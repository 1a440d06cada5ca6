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


def _box_corners(points: np.ndarray) -> np.ndarray:
    """The 8 corners of the points' bounding box (none for no points)."""
    if points.size == 0:
        return np.empty((0, 3))
    return np.array(list(product(*np.stack([points.min(axis=0), points.max(axis=0)]).T)))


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
    # What light could reach: the corners of every other instance's bounds (each mesh's box
    # found once, its corners placed per instance, so many instances cost little), and the
    # camera.
    boxes: dict[str, np.ndarray] = {}
    corners = []
    for instance in description.instances:
        if instance.material in emitting:
            continue
        if instance.mesh not in boxes:
            positions = description.meshes[instance.mesh].mesh.positions.astype(np.float64)
            boxes[instance.mesh] = _box_corners(positions)
        m = instance.transform
        corners.append(boxes[instance.mesh] @ m[:3, :3].T + m[:3, 3])
    placed = np.concatenate(corners) if corners else np.empty((0, 3))
    # Their union's corners stand for them all (so the test stays small with many instances;
    # it can only miss a warning, never give a wrong one).
    union = _box_corners(placed)
    camera = description.camera.params.get("pos")
    targets = union if camera is None else np.vstack([union, np.asarray([camera], np.float64)])
    if targets.size == 0:
        return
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

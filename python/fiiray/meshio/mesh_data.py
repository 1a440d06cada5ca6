"""MeshData, the one in-memory form every mesh reader produces, and its content checks."""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from fiiray.errors import SceneError

__all__ = ["MeshData", "check_mesh", "index_problem"]

_INDEX_LIMIT = 2**32


@dataclass(eq=False)
class MeshData:
    """A triangle mesh as the native SceneBuilder takes it.

    positions: float32 (N, 3); indices: uint32 (M, 3), counter-clockwise seen from the front;
    normals: float32 (N, 3) or None; uvs: float32 (N, 2) or None; colors: float32 (N, 3) linear
    RGB in [0, 1], or None; name: the mesh's name; material: the name of its default material,
    or None.

    Arrays are made C-contiguous in their dtype on construction (no copy when they already are),
    and shapes are checked; values are checked by :func:`check_mesh`.
    """

    positions: np.ndarray
    indices: np.ndarray
    normals: np.ndarray | None = None
    uvs: np.ndarray | None = None
    name: str = ""
    colors: np.ndarray | None = None
    material: str | None = None

    def __post_init__(self) -> None:
        self.positions = _array(self.positions, np.float32, 3, "positions")
        vertex_count = self.positions.shape[0]
        self.indices = _index_array(self.indices)
        if self.normals is not None:
            self.normals = _array(self.normals, np.float32, 3, "normals", vertex_count)
        if self.uvs is not None:
            self.uvs = _array(self.uvs, np.float32, 2, "uvs", vertex_count)
        if self.colors is not None:
            self.colors = _array(self.colors, np.float32, 3, "colors", vertex_count)

    @property
    def vertex_count(self) -> int:
        return int(self.positions.shape[0])

    @property
    def triangle_count(self) -> int:
        return int(self.indices.shape[0])


def _array(
    values: np.ndarray, dtype: type, width: int, what: str, rows: int | None = None
) -> np.ndarray:
    array = np.ascontiguousarray(values, dtype=dtype)
    if array.ndim != 2 or array.shape[1] != width:
        raise ValueError(f"{what} must have shape (N, {width}), not {array.shape}")
    if rows is not None and array.shape[0] != rows:
        raise ValueError(f"{what} has {array.shape[0]} rows but the mesh has {rows} vertices")
    return array


def _index_array(values: np.ndarray) -> np.ndarray:
    array = np.asarray(values)
    if array.dtype != np.uint32:
        # A silent cast would wrap -1 to 4294967295; refuse what uint32 cannot hold instead.
        if array.size and not np.issubdtype(array.dtype, np.integer):
            raise ValueError(f"indices must be integers, not {array.dtype}")
        if array.size and (array.min() < 0 or array.max() >= _INDEX_LIMIT):
            raise ValueError("indices must lie in [0, 2^32)")
    array = np.ascontiguousarray(array, dtype=np.uint32)
    if array.size == 0:
        array = array.reshape(0, 3)
    if array.ndim != 2 or array.shape[1] != 3:
        raise ValueError(f"indices must have shape (M, 3), not {array.shape}")
    return array


def check_mesh(mesh: MeshData, file: str | os.PathLike[str], location: str | None) -> None:
    """Raise SceneError if a vertex attribute is NaN/infinite or an index has no vertex.

    Done here, not only in the native builder, so the message can point into the mesh file.
    """
    if location is None and mesh.name:
        location = f"mesh '{mesh.name}'"

    def refuse_rows(bad_rows: np.ndarray, values: np.ndarray, what: str, fix: str) -> None:
        if bad_rows.any():
            vertex = int(np.flatnonzero(bad_rows)[0])
            raise SceneError(
                f"vertex {vertex} has {what} {tuple(float(v) for v in values[vertex])} "
                f"(such vertices: {int(bad_rows.sum())}); {fix}",
                file=file,
                location=location,
            )

    attributes = (("position", mesh.positions), ("normal", mesh.normals), ("uv", mesh.uvs))
    for what, values in (*attributes, ("colour", mesh.colors)):
        if values is not None:
            refuse_rows(
                ~np.isfinite(values).all(axis=1),
                values,
                f"a NaN or infinite {what}",
                "fix or remove them in the program that wrote the file",
            )
    if mesh.colors is not None:
        refuse_rows(
            ((mesh.colors < 0) | (mesh.colors > 1)).any(axis=1),
            mesh.colors,
            "a colour outside [0, 1]",
            "vertex colours are reflectances: scale them into [0, 1]",
        )
    problem = index_problem(mesh.indices, mesh.vertex_count)
    if problem:
        raise SceneError(problem, file=file, location=location)


def index_problem(indices: np.ndarray, vertex_count: int) -> str | None:
    """What is wrong with the first triangle whose indices (any integer dtype, shape (M, 3))
    are negative or not below ``vertex_count``; None when all are valid."""
    if indices.size == 0:
        return None
    outside = (indices < 0) | (indices >= vertex_count)
    bad_triangles = outside.any(axis=1)
    if not bad_triangles.any():
        return None
    triangle = int(np.flatnonzero(bad_triangles)[0])
    value = int(indices[triangle][outside[triangle]][0])
    count = int(bad_triangles.sum())
    if value < 0:
        return (
            f"triangle {triangle} has the negative index {value} (bad triangles: {count}); "
            "indices count from 0"
        )
    return (
        f"triangle {triangle} indexes vertex {value} but the mesh has {vertex_count} vertices "
        f"(bad triangles: {count}; indices count from 0); the file is truncated or was written "
        "with the wrong vertex count"
    )

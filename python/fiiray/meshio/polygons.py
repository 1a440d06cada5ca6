"""Fan triangulation of polygon lists, vectorised per polygon size."""

from __future__ import annotations

import numpy as np

__all__ = ["fan_triangulate"]


def fan_triangulate(corners: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    """Split polygons into triangle fans, keeping the file's polygon order.

    corners: the polygons' vertex indices one after another (length ``sizes.sum()``);
    sizes: the vertex count of each polygon, every one >= 3.
    Returns (sum(sizes - 2), 3): polygon (c0, c1, ..., ck) becomes (c0, c1, c2), (c0, c2, c3), ...
    which keeps the winding. Fans are exact for convex polygons, which is what exporters write;
    a concave polygon needs triangulating before export.
    """
    corners = np.asarray(corners)
    sizes = np.asarray(sizes, dtype=np.int64)
    if sizes.size and sizes.min() < 3:
        raise ValueError("every polygon needs at least 3 vertices")
    first_corner = np.cumsum(sizes) - sizes
    triangle_counts = sizes - 2
    first_triangle = np.cumsum(triangle_counts) - triangle_counts
    triangles = np.empty((int(triangle_counts.sum()), 3), dtype=corners.dtype)
    # One pass per distinct size: within a size every polygon has the same fan shape, so the
    # whole group is a 2-D index computation (the only Python loop is over distinct sizes).
    for size in np.unique(sizes):
        group = np.flatnonzero(sizes == size)
        fan = np.arange(int(size) - 2)
        rows = first_triangle[group, None] + fan  # (polygons, size - 2)
        start = first_corner[group, None]
        triangles[rows, 0] = corners[np.broadcast_to(start, rows.shape)]
        triangles[rows, 1] = corners[start + fan + 1]
        triangles[rows, 2] = corners[start + fan + 2]
    return triangles

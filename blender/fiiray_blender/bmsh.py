"""Writer of fiiRay's binary mesh format (.bmsh, version 1; docs/scene-format.md).

The add-on writes the format itself so that it depends on nothing but Blender."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

MAGIC = b"FIIBMSH\0"
VERSION = 1
HAS_NORMALS = 1
HAS_UVS = 2
HAS_COLORS = 4


def write_bmsh(
    path: Path,
    positions: np.ndarray,
    indices: np.ndarray,
    normals: np.ndarray | None = None,
    uvs: np.ndarray | None = None,
    colors: np.ndarray | None = None,
) -> None:
    """positions (N, 3), normals (N, 3), uvs (N, 2), colours (N, 3, linear in [0, 1]) as
    float32; indices (M, 3) as uint32."""
    flags = (
        (HAS_NORMALS if normals is not None else 0)
        | (HAS_UVS if uvs is not None else 0)
        | (HAS_COLORS if colors is not None else 0)
    )
    header = MAGIC + struct.pack("<IIQQ", VERSION, flags, len(positions), len(indices))
    with open(path, "wb") as f:
        f.write(header)
        for array in (positions, normals, uvs, colors):
            if array is not None:
                f.write(np.ascontiguousarray(array, dtype="<f4").tobytes())
        f.write(np.ascontiguousarray(indices, dtype="<u4").tobytes())

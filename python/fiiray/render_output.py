"""What a finished render writes to one output path: the beauty, the AOVs as EXR layers and,
when it was denoised, the raw image kept beside the denoised one.

An .exr holds everything in one file: the beauty as R, G, B, the raw image as Raw.R/G/B and
each AOV as its layer (aov_layers). Formats of one image (.png, .hdr) hold the beauty alone;
the raw image of a denoised render goes to NAME.raw.EXT beside it.
"""

from __future__ import annotations

from collections.abc import Mapping
from os import PathLike
from pathlib import Path

import numpy as np

from fiiray.aov_layers import aov_layers, raw_layer
from fiiray.imageio import check_image_path, write_image
from fiiray.render import ChunkBuffers


def raw_path(path: str | PathLike[str]) -> Path:
    """Where a denoised render's raw image goes beside a single-image output."""
    p = Path(path)
    return p.with_name(f"{p.stem}.raw{p.suffix}")


def write_render(
    path: str | PathLike[str],
    buffers: ChunkBuffers,
    *,
    denoised: np.ndarray | None = None,
    exposure: float = 0.0,
    metadata: Mapping[str, str] | None = None,
) -> list[Path]:
    """Write the render of `buffers` (its denoised image in `denoised`, if any) to `path`;
    returns the files written. Exposure scales the beauty and the raw image, not the AOVs;
    `metadata` goes into an .exr's header (other formats have none)."""
    p = check_image_path(path)
    raw = buffers.image()
    if p.suffix.lower() == ".exr":
        layers = aov_layers({name: buffers.aov_image(name) for name in buffers.aovs})
        if denoised is not None:
            scaled = (raw * np.float32(2.0**exposure)).astype(np.float32)
            layers.insert(0, raw_layer(scaled))
        beauty = raw if denoised is None else denoised
        write_image(p, beauty, exposure=exposure, layers=layers, metadata=metadata)
        return [p]
    if denoised is None:
        write_image(p, raw, exposure=exposure)
        return [p]
    write_image(p, denoised, exposure=exposure)
    write_image(raw_path(p), raw, exposure=exposure)
    return [p, raw_path(p)]

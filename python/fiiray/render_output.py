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
from typing import Any

import numpy as np

from fiiray.aov_layers import aov_layers, raw_layer
from fiiray.colour import DEFAULT_LOOK, DEFAULT_VIEW
from fiiray.imageio import check_image_path, write_image
from fiiray.render import ChunkBuffers
from fiiray.settings import RenderSettings


def raw_path(path: str | PathLike[str]) -> Path:
    """Where a denoised render's raw image goes beside a single-image output."""
    p = Path(path)
    return p.with_name(f"{p.stem}.raw{p.suffix}")


def render_metadata(settings: RenderSettings | Mapping[str, Any]) -> dict[str, str | float | int]:
    """What an image file says of how it was rendered: a radiance clamp makes it biased."""
    clamp = settings.clamp if isinstance(settings, RenderSettings) else settings.get("clamp", 0)
    return {"fiiray:biased": 1, "fiiray:clamp": float(clamp)} if clamp else {}


def write_render(
    path: str | PathLike[str],
    buffers: ChunkBuffers,
    *,
    denoised: np.ndarray | None = None,
    exposure: float = 0.0,
    view: str = DEFAULT_VIEW,
    look: str = DEFAULT_LOOK,
    metadata: Mapping[str, str | float | int] | None = None,
) -> list[Path]:
    """Write the render of `buffers` (its denoised image in `denoised`, if any) to `path`;
    returns the files written. Exposure scales the beauty and the raw image, not the AOVs; the
    view and look (`fiiray.colour`) make a .png's display values, EXRs stay scene-linear;
    `metadata` (e.g. `render_metadata`) goes into every file."""
    p = check_image_path(path)
    raw = buffers.image()
    if p.suffix.lower() == ".exr":
        layers = aov_layers({name: buffers.aov_image(name) for name in buffers.aovs})
        if denoised is not None:
            scaled = (raw * np.float32(2.0**exposure)).astype(np.float32)
            layers.insert(0, raw_layer(scaled))
        image = raw if denoised is None else denoised
        write_image(p, image, exposure=exposure, layers=layers, metadata=metadata)
        return [p]
    display = {"exposure": exposure, "view": view, "look": look, "metadata": metadata}
    if denoised is None:
        write_image(p, raw, **display)
        return [p]
    write_image(p, denoised, **display)
    write_image(raw_path(p), raw, **display)
    return [p, raw_path(p)]

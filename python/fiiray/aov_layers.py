"""AOVs as EXR layers, named as Blender and Nuke name them: Albedo.R/G/B, Normal.X/Y/Z,
Depth.Z, Position.X/Y/Z; and the raw image kept beside a denoised one as Raw.R/G/B."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from fiiray.imageio import ImageLayer
from fiiray.render import ChunkBuffers

# AOV name -> (layer name, channel names), in the order the layers are written.
AOV_LAYERS: dict[str, tuple[str, tuple[str, ...]]] = {
    "albedo": ("Albedo", ("R", "G", "B")),
    "normal": ("Normal", ("X", "Y", "Z")),
    "depth": ("Depth", ("Z",)),
    "position": ("Position", ("X", "Y", "Z")),
}
RAW_LAYER = "Raw"


def aov_layers(buffers: ChunkBuffers, names: Iterable[str] | None = None) -> list[ImageLayer]:
    """The AOVs of `buffers` (those in `names`, default all rendered) as image layers."""
    wanted = set(buffers.aovs if names is None else names)
    return [
        ImageLayer(layer, channels, buffers.aov_image(name))
        for name, (layer, channels) in AOV_LAYERS.items()
        if name in wanted
    ]


def raw_layer(image: np.ndarray) -> ImageLayer:
    """The image before denoising, as the Raw layer."""
    return ImageLayer(RAW_LAYER, ("R", "G", "B"), image)

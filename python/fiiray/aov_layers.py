"""AOVs as EXR layers, named as Blender and Nuke name them: Albedo.R/G/B, Normal.X/Y/Z,
Depth.Z, Position.X/Y/Z, Emit.R/G/B; and the raw image kept beside a denoised one as Raw.R/G/B."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from fiiray.imageio import ImageLayer

# AOV name -> (layer name, channel names), in the order the layers are written.
AOV_LAYERS: dict[str, tuple[str, tuple[str, ...]]] = {
    "albedo": ("Albedo", ("R", "G", "B")),
    "normal": ("Normal", ("X", "Y", "Z")),
    "depth": ("Depth", ("Z",)),
    "position": ("Position", ("X", "Y", "Z")),
    "emission": ("Emit", ("R", "G", "B")),  # Blender's name for its emission pass
}
RAW_LAYER = "Raw"


def aov_layers(images: Mapping[str, np.ndarray]) -> list[ImageLayer]:
    """AOV pixel values by name (e.g. ChunkBuffers.aov_image of each) as image layers."""
    return [
        ImageLayer(layer, channels, images[name])
        for name, (layer, channels) in AOV_LAYERS.items()
        if name in images
    ]


def raw_layer(image: np.ndarray) -> ImageLayer:
    """The image before denoising, as the Raw layer."""
    return ImageLayer(RAW_LAYER, ("R", "G", "B"), image)

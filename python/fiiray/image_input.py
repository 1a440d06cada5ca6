"""Images that scenes read as input (environment maps now, textures later), as linear float.

Floating-point files (EXR, HDR, float TIFF) hold linear values and are taken as they are;
8- and 16-bit files hold sRGB-encoded values and are decoded to linear unless marked raw (data
such as normal or roughness maps). Everything goes through OpenImageIO; the header is checked
before any pixel is read, so a huge or corrupt file costs nothing.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from fiiray.imageio import srgb_eotf

# The largest image a scene may use: 2^27 texels (16384 x 8192), 1.5 GiB as float RGB.
MAX_TEXELS = 1 << 27
MAX_SIDE = 32768


class ImageInputError(ValueError):
    """An input image that cannot be used; the message says why and what to do."""


def _details(geterror: Callable[[], str], fallback: str) -> str:
    """OpenImageIO's message, or `fallback` when it has none or it is not text (a corrupt
    file's bytes can end up in it)."""
    try:
        return geterror().strip() or fallback
    except UnicodeDecodeError:
        return fallback


def read_linear_image(path: Path, *, raw: bool = False) -> np.ndarray:
    """The image at `path` as float32 (height, width, channels), linear unless `raw`."""
    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        detail = _details(oiio.geterror, "not an image OpenImageIO can read")
        raise ImageInputError(f"cannot read '{path.name}' as an image ({detail})")
    try:
        spec = inp.spec()
        w, h = spec.width, spec.height
        if not (0 < w <= MAX_SIDE and 0 < h <= MAX_SIDE) or w * h > MAX_TEXELS:
            raise ImageInputError(
                f"'{path.name}' is {w} x {h} texels; images may have at most {MAX_TEXELS:,} "
                f"texels and {MAX_SIDE} per side: scale it down"
            )
        stored_as_float = spec.format.basetype in (oiio.HALF, oiio.FLOAT, oiio.DOUBLE)
        pixels = inp.read_image(oiio.FLOAT)
        if pixels is None:
            detail = _details(inp.geterror, "truncated or corrupt")
            raise ImageInputError(f"cannot read the pixels of '{path.name}' ({detail})")
    finally:
        inp.close()
    a = np.asarray(pixels, dtype=np.float32).reshape(h, w, -1)
    if not stored_as_float and not raw:
        colour = min(a.shape[2], 3)
        a[..., :colour] = srgb_eotf(a[..., :colour])
    return a


def read_environment_map(path: Path) -> np.ndarray:
    """A lat-long environment map as linear float32 (height, width, 3)."""
    a = read_linear_image(path)
    h, w = a.shape[:2]
    if w != 2 * h:
        raise ImageInputError(
            f"'{path.name}' is {w} x {h} texels; a lat-long (equirectangular) environment map "
            "is twice as wide as it is high: convert the map to that layout"
        )
    rgb = np.repeat(a[..., :1], 3, axis=2) if a.shape[2] < 3 else a[..., :3]
    if not np.isfinite(rgb).all() or (rgb < 0).any():
        raise ImageInputError(
            f"'{path.name}' has negative, NaN or infinite texels; repair or re-export the map"
        )
    if not (rgb > 0).any():
        raise ImageInputError(
            f"'{path.name}' is black everywhere; use <environment type=\"black\"/> instead"
        )
    return np.ascontiguousarray(rgb)

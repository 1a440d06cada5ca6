"""Images that scenes read as input: environment maps and textures.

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

from fiiray.srgb import srgb_eotf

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


def _open_checked(path: Path) -> oiio.ImageInput:
    """The image at `path`, opened, its size checked against the limits."""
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
    except BaseException:
        inp.close()
        raise
    return inp


def _read_pixels(inp: oiio.ImageInput, path: Path, fmt: object) -> np.ndarray:
    pixels = inp.read_image(fmt)
    if pixels is None:
        detail = _details(inp.geterror, "truncated or corrupt")
        raise ImageInputError(f"cannot read the pixels of '{path.name}' ({detail})")
    spec = inp.spec()
    return np.asarray(pixels).reshape(spec.height, spec.width, -1)


def read_linear_image(path: Path, *, raw: bool = False) -> np.ndarray:
    """The image at `path` as float32 (height, width, channels), linear unless `raw`."""
    inp = _open_checked(path)
    try:
        spec = inp.spec()
        stored_as_float = spec.format.basetype in (oiio.HALF, oiio.FLOAT, oiio.DOUBLE)
        a = _read_pixels(inp, path, oiio.FLOAT).astype(np.float32, copy=False)
    finally:
        inp.close()
    if not stored_as_float and not raw:
        colour = _colour_channels(a.shape[2])
        a[..., :colour] = srgb_eotf(a[..., :colour])
    return a


def _colour_channels(channels: int) -> int:
    """How many leading channels hold colour (the rest is alpha)."""
    return 3 if channels >= 3 else 1


MAX_TEXTURE_CHANNELS = 4


def read_texture_image(path: Path, color_space: str) -> tuple[np.ndarray, bool]:
    """A texture's texels and whether they are linear: 8-bit files stay uint8 (sRGB-encoded
    unless ``color_space`` is "linear"; the native side decodes them by table), others become
    linear float32. ``color_space`` is "auto" (float files linear, integer files sRGB), "srgb"
    or "linear"."""
    inp = _open_checked(path)
    try:
        spec = inp.spec()
        if spec.nchannels > MAX_TEXTURE_CHANNELS:
            raise ImageInputError(
                f"'{path.name}' has {spec.nchannels} channels; a texture takes 1 to 4 "
                "(grey, grey + alpha, RGB, RGBA): save it with fewer"
            )
        stored_as_float = spec.format.basetype in (oiio.HALF, oiio.FLOAT, oiio.DOUBLE)
        linear = color_space == "linear" or (color_space == "auto" and stored_as_float)
        if spec.format.basetype == oiio.UINT8:
            return np.ascontiguousarray(_read_pixels(inp, path, oiio.UINT8)), linear
        a = _read_pixels(inp, path, oiio.FLOAT).astype(np.float32, copy=False)
    finally:
        inp.close()
    if not linear:
        colour = _colour_channels(a.shape[2])
        a[..., :colour] = srgb_eotf(a[..., :colour])
    if not np.isfinite(a).all():
        raise ImageInputError(f"'{path.name}' has NaN or infinite texels; repair or re-export it")
    return np.ascontiguousarray(a), True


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

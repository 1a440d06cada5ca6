"""Image files for renders: linear float for .exr/.hdr, display-encoded 8-bit for .png.

Everything goes through OpenImageIO so that the formats are written by a maintained library; this
module only decides the pixel encoding per extension. EXRs stay scene-linear and say so: their
`chromaticities` attribute names fiiRay's working space (Rec.709 primaries, D65 white). PNGs
go through a display view and look (`fiiray.colour`, OpenColorIO).
"""

from __future__ import annotations

import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from os import PathLike
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from fiiray.colour import (
    CHROMATICITIES,
    DEFAULT_LOOK,
    DEFAULT_VIEW,
    check_look,
    check_view,
    display,
)

# Extension -> whether the format stores linear floats (True) or display-referred 8-bit (False).
_FORMATS: dict[str, bool] = {".exr": True, ".hdr": True, ".png": False}


@dataclass(frozen=True)
class ImageLayer:
    """Channels stored beside the beauty in an EXR, named `name.channel` (e.g. Albedo.R)."""

    name: str
    channels: tuple[str, ...]  # e.g. ("R", "G", "B") or ("X", "Y", "Z")
    pixels: np.ndarray  # (H, W, len(channels)), linear, written as float32


def supported_extensions() -> list[str]:
    return sorted(_FORMATS)


def check_image_path(path: str | PathLike[str]) -> Path:
    """Return `path` as a Path, or raise ValueError if its extension is not a supported format.

    Callers that render for a long time check the output path with this first so that a typo in
    the extension fails before the render, not after it.
    """
    p = Path(path)
    if p.suffix.lower() not in _FORMATS:
        allowed = ", ".join(supported_extensions())
        shown = p.suffix or "no extension"
        raise ValueError(f"image '{p}': unsupported extension ({shown}); use {allowed}")
    return p


def tone_map(
    rgb: np.ndarray,
    exposure: float = 0.0,
    gamma: float | None = None,
    view: str = DEFAULT_VIEW,
    look: str = DEFAULT_LOOK,
) -> np.ndarray:
    """Linear radiance -> 8-bit display values: scale by 2**exposure, the look and the view
    (`fiiray.colour`; the default `standard` is the sRGB curve of the clamped values), round.

    A gamma replaces the standard view's sRGB curve by x**(1/gamma) (the original viewer's
    adjustment); it goes with no other view or look. NaN becomes 0 and +inf 255 so one broken
    pixel does not poison the conversion.
    """
    if gamma is None:
        return np.round(display(rgb, view, look, exposure) * 255.0).astype(np.uint8)
    if view != DEFAULT_VIEW or look != DEFAULT_LOOK:
        raise ValueError(
            f"gamma replaces the standard view's sRGB curve; it cannot go with view '{view}' "
            f"and look '{look}': leave gamma out or use view '{DEFAULT_VIEW}' without a look"
        )
    x = np.asarray(rgb, dtype=np.float64) * (2.0**exposure)
    x = np.nan_to_num(x, nan=0.0, posinf=1.0, neginf=0.0)
    encoded = np.power(np.clip(x, 0.0, 1.0), 1.0 / gamma)
    return np.round(encoded * 255.0).astype(np.uint8)


def _as_image_array(rgb: np.ndarray) -> np.ndarray:
    a = np.asarray(rgb)
    if a.ndim == 2:
        a = a[:, :, None]
    if a.ndim != 3 or a.shape[2] not in (1, 3, 4) or a.shape[0] == 0 or a.shape[1] == 0:
        raise ValueError(
            f"image must have shape (H, W), (H, W, 1), (H, W, 3) or (H, W, 4); got {a.shape}"
        )
    if not np.issubdtype(a.dtype, np.number) or np.issubdtype(a.dtype, np.complexfloating):
        raise ValueError(f"image must hold real numbers; got dtype {a.dtype}")
    return a


def _with_layers(
    beauty: np.ndarray, layers: Sequence[ImageLayer], path: Path
) -> tuple[np.ndarray, list[str]]:
    """The beauty's channels (R, G, B[, A]) followed by every layer's, and their names."""
    h, w, c = beauty.shape
    names = list(oiio.ImageSpec(w, h, c, oiio.FLOAT).channelnames)  # OIIO's: R, G, B, A
    planes = [beauty]
    for layer in layers:
        pixels = _as_image_array(layer.pixels).astype(np.float32)
        if pixels.shape != (*beauty.shape[:2], len(layer.channels)):
            raise ValueError(
                f"image '{path}': layer {layer.name} has shape {pixels.shape}, expected "
                f"{(*beauty.shape[:2], len(layer.channels))}"
            )
        names += [f"{layer.name}.{c}" for c in layer.channels]
        planes.append(pixels)
    if len(set(names)) != len(names):
        raise ValueError(f"image '{path}': channel names repeat: {', '.join(names)}")
    return np.concatenate(planes, axis=2), names


def write_image(
    path: str | PathLike[str],
    rgb: np.ndarray,
    exposure: float = 0.0,
    gamma: float | None = None,
    layers: Sequence[ImageLayer] = (),
    view: str = DEFAULT_VIEW,
    look: str = DEFAULT_LOOK,
    metadata: Mapping[str, str | float | int] | None = None,
) -> None:
    """Write linear radiance `rgb` (H, W, 3) to `path`; the extension picks the encoding.

    .exr and .hdr store linear float32 (exposure is applied as a 2**exposure scale so that the same
    flag means the same thing for every format; the default 0 leaves values untouched); an .exr
    names its primaries and white in `chromaticities`. .png stores 8-bit display values after
    `tone_map` (the view and look, or the given gamma); float formats ignore view and look,
    which are checked all the same. `layers` (EXR only) are stored as they are, beside the
    beauty, as `layer.channel` channels. `metadata` become the file's attributes (EXR header
    fields, PNG text), e.g. `render_metadata`'s.
    """
    p = check_image_path(path)
    a = _as_image_array(rgb)
    if layers and p.suffix.lower() != ".exr":
        raise ValueError(f"image '{p}': only .exr files hold layers besides the image")
    names: list[str] | None = None
    if _FORMATS[p.suffix.lower()]:
        pixels = a.astype(np.float32)
        if exposure != 0.0:
            pixels = (pixels * np.float32(2.0**exposure)).astype(np.float32)
        if layers:
            pixels, names = _with_layers(pixels, layers, p)
        h, w, c = pixels.shape
        spec = oiio.ImageSpec(w, h, c, oiio.FLOAT)
        if names is not None:
            spec.channelnames = tuple(names)
        if p.suffix.lower() == ".exr":
            # Lossless and well supported; the default would also be lossless but say it explicitly.
            spec.attribute("compression", "zip")
            spec.attribute("chromaticities", oiio.TypeDesc("float[8]"), CHROMATICITIES)
        check_view(view)
        check_look(look)
    else:
        h, w, c = a.shape
        pixels = tone_map(a, exposure, gamma, view, look)
        spec = oiio.ImageSpec(w, h, c, oiio.UINT8)
    for name, value in (metadata or {}).items():
        spec.attribute(name, value)
    out = oiio.ImageOutput.create(str(p))
    if out is None:
        raise OSError(f"cannot write image '{p}': {oiio.geterror() or 'no writer for this format'}")
    try:
        if not out.open(str(p), spec):
            raise OSError(f"cannot write image '{p}': {out.geterror() or 'open failed'}")
        if not out.write_image(np.ascontiguousarray(pixels)):
            raise OSError(f"cannot write image '{p}': {out.geterror() or 'write failed'}")
    finally:
        out.close()


def encode_image(
    rgb: np.ndarray,
    extension: str,
    exposure: float = 0.0,
    gamma: float | None = None,
    layers: Sequence[ImageLayer] = (),
    view: str = DEFAULT_VIEW,
    look: str = DEFAULT_LOOK,
    metadata: Mapping[str, str | float | int] | None = None,
) -> bytes:
    """The bytes of the file `write_image` would write for this extension (e.g. ".png")."""
    with tempfile.TemporaryDirectory(prefix="fiiray-image-") as folder:
        path = Path(folder) / f"image{extension}"
        write_image(path, rgb, exposure, gamma, layers, view, look, metadata)
        return path.read_bytes()


def read_image(path: str | PathLike[str]) -> np.ndarray:
    """Read an image as float32 (H, W, C).

    .exr/.hdr give the stored linear values; 8-bit formats give the stored display values divided
    by 255 (no inverse OETF: the file holds a tone-mapped picture, not radiance).
    """
    p = check_image_path(path)
    if not p.is_file():
        raise FileNotFoundError(f"cannot read image '{p}': no such file")
    inp = oiio.ImageInput.open(str(p))
    if inp is None:
        raise OSError(f"cannot read image '{p}': {oiio.geterror()}")
    try:
        pixels = inp.read_image(oiio.FLOAT)
        if pixels is None:
            raise OSError(f"cannot read image '{p}': {inp.geterror()}")
    finally:
        inp.close()
    a = np.asarray(pixels, dtype=np.float32)
    if a.ndim == 2:
        a = a[:, :, None]
    return a


def read_channels(path: str | PathLike[str]) -> dict[str, np.ndarray]:
    """Every channel of an image file by its name (R, G, B, Albedo.R, ...), as float32 (H, W)."""
    p = check_image_path(path)
    inp = oiio.ImageInput.open(str(p))
    if inp is None:
        raise OSError(f"cannot read image '{p}': {oiio.geterror()}")
    try:
        names = list(inp.spec().channelnames)
        pixels = inp.read_image(oiio.FLOAT)
        if pixels is None:
            raise OSError(f"cannot read image '{p}': {inp.geterror()}")
    finally:
        inp.close()
    a = np.asarray(pixels, dtype=np.float32).reshape(*np.shape(pixels)[:2], len(names))
    return {name: a[..., i] for i, name in enumerate(names)}

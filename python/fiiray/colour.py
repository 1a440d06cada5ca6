"""Display transforms through OpenColorIO: fiiRay's scene-linear Rec.709 (its working space) to
sRGB display values in [0, 1], by view and look, with an exposure in stops applied first.

Views (`VIEWS`): `standard`, the default, the sRGB curve of the clamped linear values (what
fiiRay always wrote; OpenColorIO's "sRGB Encoded Rec.709 (sRGB)"); `filmic`, fiiRay's own
log2 allocation and sigmoid (`fiiray.filmic`); `aces`, the ACES 1.0 SDR Video output transform
(RRT + ODT) for an sRGB display. Looks (`LOOKS`) work in scene-linear before the view:
`none`, `high-contrast` and `low-contrast` (a power about mid grey, i.e. contrast in stops)
and `gamut-compress` (ACES 1.3's reference gamut compression, for saturated colours outside
what the display can show).

The colour spaces, the ACES transforms and the gamut compression are those of OpenColorIO's
built-in CG config, pinned by name (`CONFIG`) so that a newer OpenColorIO, whose default config
may move on, gives the same pictures. Processors run on the CPU without OpenColorIO's fast
approximations (OPTIMIZATION_LOSSLESS) and are made once per (view, look).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np
import PyOpenColorIO as ocio

from fiiray import filmic

CONFIG = "ocio://cg-config-v2.2.0_aces-v1.3_ocio-v2.4"
WORKING_SPACE = "Linear Rec.709 (sRGB)"
DISPLAY = "sRGB - Display"
DEFAULT_VIEW = "standard"
DEFAULT_LOOK = "none"
# The working space's primaries and white (Rec.709 / sRGB, D65) as OpenEXR's `chromaticities`:
# red x, y, green x, y, blue x, y, white x, y.
CHROMATICITIES = (0.64, 0.33, 0.30, 0.60, 0.15, 0.06, 0.3127, 0.3290)
# What +inf becomes before a view (NaN and -inf become 0): far above white in every view.
_BRIGHTEST = 65504.0


@dataclass(frozen=True)
class Transform:
    """A view or a look: its description and how to make its OpenColorIO transform."""

    description: str
    make: Callable[[], ocio.Transform | None]


def _clamp() -> ocio.RangeTransform:
    return ocio.RangeTransform(minInValue=0.0, maxInValue=1.0, minOutValue=0.0, maxOutValue=1.0)


def _contrast(contrast: float) -> ocio.ExposureContrastTransform:
    # Linear style: out = pivot * (in / pivot)^contrast, a contrast in stops about mid grey.
    return ocio.ExposureContrastTransform(
        style=ocio.EXPOSURE_CONTRAST_LINEAR, contrast=contrast, pivot=filmic.MID_GREY
    )


VIEWS: dict[str, Transform] = {
    "standard": Transform(
        "the sRGB curve of the clamped linear values, no tone mapping (the default)",
        lambda: ocio.ColorSpaceTransform(src=WORKING_SPACE, dst="sRGB Encoded Rec.709 (sRGB)"),
    ),
    "filmic": Transform(
        "fiiRay's filmic curve: 16.5 stops (2^-10 to 2^6.5 of mid grey) rolled off to black "
        "and white, bright colours going to white; mid grey as in standard",
        filmic.transform,
    ),
    "aces": Transform(
        "ACES 1.0 SDR Video output transform (RRT + ODT) on an sRGB display",
        lambda: ocio.DisplayViewTransform(
            src=WORKING_SPACE, display=DISPLAY, view="ACES 1.0 - SDR Video"
        ),
    ),
}

LOOKS: dict[str, Transform] = {
    "none": Transform("no look", lambda: None),
    "high-contrast": Transform("contrast 1.25 about mid grey", lambda: _contrast(1.25)),
    "low-contrast": Transform("contrast 0.8 about mid grey", lambda: _contrast(0.8)),
    "gamut-compress": Transform(
        "ACES 1.3 reference gamut compression: out-of-gamut colours brought inside",
        lambda: ocio.LookTransform(
            src=WORKING_SPACE, dst=WORKING_SPACE, looks="ACES 1.3 Reference Gamut Compression"
        ),
    ),
}


def check_view(view: str) -> str:
    if view not in VIEWS:
        raise ValueError(f"unknown view '{view}'; use one of: {', '.join(VIEWS)}")
    return view


def check_look(look: str) -> str:
    if look not in LOOKS:
        raise ValueError(f"unknown look '{look}'; use one of: {', '.join(LOOKS)}")
    return look


@cache
def config() -> ocio.Config:
    return ocio.Config.CreateFromFile(CONFIG)


@cache
def processor(view: str = DEFAULT_VIEW, look: str = DEFAULT_LOOK) -> ocio.CPUProcessor:
    """Linear Rec.709 in, display values clamped to [0, 1] out: the look, then the view."""
    steps = [LOOKS[check_look(look)].make(), VIEWS[check_view(view)].make(), _clamp()]
    group = ocio.GroupTransform([s for s in steps if s is not None])
    return config().getProcessor(group).getOptimizedCPUProcessor(ocio.OPTIMIZATION_LOSSLESS)


def apply(rgb: np.ndarray, view: str = DEFAULT_VIEW, look: str = DEFAULT_LOOK) -> np.ndarray:
    """`processor(view, look)` on linear RGB (..., 3): float32 display values in [0, 1]."""
    pixels = np.array(rgb, dtype=np.float32, order="C")  # a copy: OpenColorIO works in place
    if pixels.shape[-1] != 3:
        raise ValueError(f"colour transforms take RGB (..., 3); got shape {pixels.shape}")
    return _apply_in_place(pixels, view, look)


def _apply_in_place(pixels: np.ndarray, view: str, look: str) -> np.ndarray:
    if pixels.size:
        processor(view, look).applyRGB(pixels.reshape(-1, 1, 3))
    # A NaN the transforms made of an extreme input is black, as a NaN input is.
    return np.nan_to_num(pixels, copy=False, nan=0.0)


def display(
    rgb: np.ndarray, view: str = DEFAULT_VIEW, look: str = DEFAULT_LOOK, exposure: float = 0.0
) -> np.ndarray:
    """Linear radiance (H, W, C) to display values in [0, 1] (float32): scaled by 2**exposure in
    scene-linear, then the look and the view. NaN and -inf are black, +inf white. One channel is
    grey; a fourth (alpha) is kept linear, clamped to [0, 1]."""
    x = np.asarray(rgb)
    channels = x.shape[-1]
    if channels not in (1, 3, 4):
        raise ValueError(f"display takes grey, RGB or RGBA (..., 1, 3 or 4); got shape {x.shape}")
    pixels = np.empty((*x.shape[:-1], 3), dtype=np.float32)
    pixels[...] = x[..., :1] if channels == 1 else x[..., :3]
    if exposure != 0.0:
        pixels *= np.float32(2.0**exposure)
    np.nan_to_num(pixels, copy=False, nan=0.0, posinf=_BRIGHTEST, neginf=0.0)
    out = _apply_in_place(pixels, check_view(view), check_look(look))
    if channels == 1:
        return out[..., :1].copy()
    if channels == 4:
        alpha = np.clip(np.nan_to_num(x[..., 3:], nan=0.0), 0.0, 1.0).astype(np.float32)
        return np.concatenate([out, alpha], axis=-1)
    return out

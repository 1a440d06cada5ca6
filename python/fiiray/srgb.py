"""The sRGB transfer functions (IEC 61966-2-1), in float64 numpy: for textures, vertex colours and
the filmic view's pivot (the display transforms themselves run in OpenColorIO, `colour`)."""

from __future__ import annotations

import numpy as np

GAMMA = 2.4
OFFSET = 0.055


def srgb_oetf(linear: np.ndarray) -> np.ndarray:
    """The sRGB opto-electronic transfer function (IEC 61966-2-1), for values in [0, 1]."""
    x = np.asarray(linear, dtype=np.float64)
    curve = (1 + OFFSET) * np.power(np.maximum(x, 0.0), 1 / GAMMA) - OFFSET
    return np.where(x <= 0.0031308, 12.92 * x, curve)


def srgb_eotf(encoded: np.ndarray) -> np.ndarray:
    """The inverse of srgb_oetf: sRGB-encoded values in [0, 1] to linear, as float32."""
    x = np.asarray(encoded, dtype=np.float32)
    return np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4).astype(np.float32)

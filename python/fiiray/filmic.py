"""fiiRay's filmic view: scene-linear Rec.709 to sRGB display values, as an OpenColorIO chain.

Defined here from first principles (no other renderer's curve or LUT):

1. Inset: each channel is mixed with the pixel's luminance, x' = (1 - a) x + a Y. Grey stays
   grey; a very bright saturated colour then has energy in every channel, so the curve's
   shoulder takes it toward white (a per-channel curve alone keeps a bright pure red pure red).
2. Log2 allocation: t = (log2(x' / 0.18) - LOG2_MIN) / (LOG2_MAX - LOG2_MIN), clamped to [0, 1]:
   16.5 stops, black at 2^-10 and white at 2^+6.5 times mid grey.
3. Sigmoid: t -> sRGB-encoded display value e, through the pivot (t of mid grey, the sRGB
   code of 0.18) with the slope of the plain sRGB curve there, so mid grey and the contrast
   of mid-tones match the standard view; each side is the algebraic sigmoid s(u) = u / (1 +
   u^2)^(1/2) scaled to end exactly at 0 and 1. Monotone, C1 at the pivot.
4. Decode e to display-linear, undo the inset (its inverse matrix; mid-tones, where the curve's
   log-log slope is about 1, get their saturation back), clamp to [0, 1] and encode as sRGB.

Step 3 is sampled into a 1D LUT of LUT_SIZE entries over t (linear interpolation; 2e-7 from
the formula on greys); the rest are OpenColorIO's own matrix, log and exponent transforms.
"""

from __future__ import annotations

import numpy as np
import PyOpenColorIO as ocio

from fiiray.srgb import GAMMA as SRGB_GAMMA
from fiiray.srgb import OFFSET as SRGB_OFFSET
from fiiray.srgb import srgb_oetf

MID_GREY = 0.18
LOG2_MIN = -10.0  # stops below mid grey that map to black
LOG2_MAX = 6.5  # stops above mid grey that map to white
INSET = 0.2  # how much of each channel is replaced by the luminance before the curve
SIGMOID_POWER = 2.0  # k of s(u) = u / (1 + u^k)^(1/k): larger is a harder toe and shoulder
LUT_SIZE = 4096
REC709_LUMINANCE = (0.2126, 0.7152, 0.0722)

PIVOT_T = -LOG2_MIN / (LOG2_MAX - LOG2_MIN)
PIVOT_E = float(srgb_oetf(np.float64(MID_GREY)))


def _srgb_slope_at_grey() -> float:
    """d(sRGB code)/dt at mid grey: the standard view's contrast there, per unit of t."""
    x = MID_GREY
    per_linear = (1 + SRGB_OFFSET) / SRGB_GAMMA * x ** (1 / SRGB_GAMMA - 1)
    return per_linear * x * np.log(2.0) * (LOG2_MAX - LOG2_MIN)


def _sigmoid(u: np.ndarray | float) -> np.ndarray:
    u = np.asarray(u, dtype=np.float64)
    return u / (1.0 + u**SIGMOID_POWER) ** (1.0 / SIGMOID_POWER)


def _scale_for_slope(width: float, height: float, slope: float) -> float:
    """The m for which height * s(m u) / s(m width) has `slope` at u = 0 (bisection: the slope
    height * m / s(m width) grows with m from the chord's height / width)."""
    low, high = 1e-6, 1e6
    for _ in range(200):
        m = (low * high) ** 0.5
        if height * m / float(_sigmoid(m * width)) < slope:
            low = m
        else:
            high = m
    return m


SLOPE = _srgb_slope_at_grey()
_UPPER = _scale_for_slope(1.0 - PIVOT_T, 1.0 - PIVOT_E, SLOPE)
_LOWER = _scale_for_slope(PIVOT_T, PIVOT_E, SLOPE)


def curve(t: np.ndarray) -> np.ndarray:
    """Step 3: log-encoded t in [0, 1] to the sRGB-encoded display value."""
    t = np.clip(np.asarray(t, dtype=np.float64), 0.0, 1.0)
    up = _sigmoid(_UPPER * np.maximum(t - PIVOT_T, 0.0)) / _sigmoid(_UPPER * (1.0 - PIVOT_T))
    down = _sigmoid(_LOWER * np.maximum(PIVOT_T - t, 0.0)) / _sigmoid(_LOWER * PIVOT_T)
    return np.where(t >= PIVOT_T, PIVOT_E + (1.0 - PIVOT_E) * up, PIVOT_E * (1.0 - down))


def inset_matrix() -> np.ndarray:
    """Step 1 as a 3x3 matrix: (1 - a) I + a (each row the luminance weights)."""
    return (1.0 - INSET) * np.eye(3) + INSET * np.tile(REC709_LUMINANCE, (3, 1))


def _matrix(m: np.ndarray) -> ocio.MatrixTransform:
    m44 = np.eye(4)
    m44[:3, :3] = m
    return ocio.MatrixTransform(matrix=[float(v) for v in m44.ravel()])


def _srgb(direction: ocio.TransformDirection) -> ocio.ExponentWithLinearTransform:
    return ocio.ExponentWithLinearTransform(
        gamma=[SRGB_GAMMA] * 3 + [1.0], offset=[SRGB_OFFSET] * 3 + [0.0], direction=direction
    )


def transform() -> ocio.GroupTransform:
    """The whole view, linear Rec.709 in, sRGB display code values in [0, 1] out."""
    log2 = ocio.LogAffineTransform(
        logSideSlope=[1.0 / (LOG2_MAX - LOG2_MIN)] * 3,
        logSideOffset=[PIVOT_T] * 3,
        linSideSlope=[1.0 / MID_GREY] * 3,
    )
    log2.setBase(2.0)
    lut = ocio.Lut1DTransform(length=LUT_SIZE, interpolation=ocio.INTERP_LINEAR)
    e = curve(np.linspace(0.0, 1.0, LUT_SIZE)).astype(np.float32)
    lut.setData(np.repeat(e, 3))
    inset = inset_matrix()
    return ocio.GroupTransform(
        [
            _matrix(inset),
            # Non-positive values would be -inf in the log; they are black anyway.
            ocio.RangeTransform(minInValue=1e-10, minOutValue=1e-10),
            log2,
            lut,  # clamps t to [0, 1]: the LUT's domain
            _srgb(ocio.TRANSFORM_DIR_FORWARD),
            _matrix(np.linalg.inv(inset)),
            ocio.RangeTransform(minInValue=0.0, maxInValue=1.0, minOutValue=0.0, maxOutValue=1.0),
            _srgb(ocio.TRANSFORM_DIR_INVERSE),
        ]
    )

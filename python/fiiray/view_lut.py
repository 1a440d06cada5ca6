"""A view and look baked into a 3D LUT, for displays that apply it themselves (the viewer, which
tone-maps float images in the browser and so needs no request per exposure change).

The LUT's input is a log2 shaper per channel: u = (log2(x / MID_GREY) - LOG2_MIN) / (LOG2_MAX -
LOG2_MIN), clamped to [0, 1] (0 and below map to u = 0); the table holds the display values of
SIZE^3 lattice points of u, evaluated by the view's own OpenColorIO processor. Between lattice
points a display interpolates trilinearly. Values red fastest: entry (r, g, b) is at
((b * SIZE + g) * SIZE + r) * 3.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

from fiiray.colour import DEFAULT_LOOK, DEFAULT_VIEW, apply, check_look, check_view
from fiiray.filmic import MID_GREY

SIZE = 65
# Stops around mid grey the shaper spans: below, display values are 0 in every view (0.18 *
# 2^-14 is 1.1e-5, code 0.04 of 255 in the standard view); above, every view shows white.
LOG2_MIN = -14.0
LOG2_MAX = 10.0


@dataclass(frozen=True)
class ViewLut:
    view: str
    look: str
    size: int
    log2_min: float
    log2_max: float
    mid_grey: float
    table: np.ndarray  # (size, size, size, 3) float32, indexed [b, g, r]


def shaper(linear: np.ndarray) -> np.ndarray:
    """Linear values to the LUT's coordinate u in [0, 1]."""
    x = np.maximum(np.asarray(linear, dtype=np.float64), 2.0**LOG2_MIN * MID_GREY)
    return np.clip((np.log2(x / MID_GREY) - LOG2_MIN) / (LOG2_MAX - LOG2_MIN), 0.0, 1.0)


@cache
def bake(view: str = DEFAULT_VIEW, look: str = DEFAULT_LOOK, size: int = SIZE) -> ViewLut:
    check_view(view)
    check_look(look)
    nodes = MID_GREY * 2.0 ** np.linspace(LOG2_MIN, LOG2_MAX, size)
    b, g, r = np.meshgrid(nodes, nodes, nodes, indexing="ij")
    table = apply(np.stack([r, g, b], axis=-1), view, look)
    return ViewLut(view, look, size, LOG2_MIN, LOG2_MAX, MID_GREY, table)

"""/api/v1/colour: the display views and looks (fiiray.colour), and each baked into a 3D LUT for
a viewer that applies it to float images itself."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, Response

from fiiray import colour
from fiiray.service.api_document import binary
from fiiray.service.auth import READ
from fiiray.service.models import ColourTransform, ColourViews, LookName, ViewName
from fiiray.view_lut import bake

router = APIRouter(prefix="/api/v1/colour", tags=["colour"])

LUT_HEADERS = {
    "X-Lut-Size": ("integer", "Lattice points per axis (N)"),
    "X-Lut-Log2-Min": ("number", "Stops below mid grey at the first lattice point"),
    "X-Lut-Log2-Max": ("number", "Stops above mid grey at the last lattice point"),
    "X-Lut-Mid-Grey": ("number", "The linear value the shaper's stops count from"),
}


def _options(transforms: dict[str, colour.Transform]) -> list[ColourTransform]:
    return [ColourTransform(name=n, description=t.description) for n, t in transforms.items()]


@router.get("/views", response_model=ColourViews, dependencies=[READ.depends])
def colour_views() -> ColourViews:
    """The views and looks the image endpoints and `fiiray render --view/--look` take."""
    return ColourViews(
        views=_options(colour.VIEWS),
        looks=_options(colour.LOOKS),
        default_view=colour.DEFAULT_VIEW,
        default_look=colour.DEFAULT_LOOK,
        working_space=colour.WORKING_SPACE,
        display=colour.DISPLAY,
        config=colour.CONFIG,
    )


@router.get(
    "/views/{view}/lut",
    dependencies=[READ.depends],
    response_class=Response,
    responses=binary(
        "application/octet-stream",
        "N^3 RGB display values as little-endian float32, red fastest: entry (r, g, b) at "
        "((b N + g) N + r) * 3. Lattice point i of a channel is the linear value mid_grey * "
        "2^(log2_min + i (log2_max - log2_min) / (N - 1)); a display takes a channel's "
        "log2(x / mid_grey) to that scale (clamped) and interpolates trilinearly",
        headers={
            name: {"description": text, "schema": {"type": kind}}
            for name, (kind, text) in LUT_HEADERS.items()
        },
    ),
)
def colour_lut(
    view: ViewName,
    look: Annotated[LookName, Query(description="Look before the view")] = colour.DEFAULT_LOOK,
) -> Response:
    """The view (after the look) as a 3D LUT on a log2 shaper, evaluated by its OpenColorIO
    processor; exposure is the display's, applied to the linear values before the shaper."""
    lut = bake(view, look)
    headers = {
        "X-Lut-Size": str(lut.size),
        "X-Lut-Log2-Min": str(lut.log2_min),
        "X-Lut-Log2-Max": str(lut.log2_max),
        "X-Lut-Mid-Grey": str(lut.mid_grey),
    }
    data = lut.table.astype("<f4").tobytes()
    return Response(data, media_type="application/octet-stream", headers=headers)

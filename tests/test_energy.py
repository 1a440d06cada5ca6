"""Energy conservation against analytic answers: white furnaces and a glowing closed box."""

import numpy as np
import pytest
from analytic_scenes import furnace, glowing_box

from fiiray import _native

RES = 32


def render_mean(scene: _native.Scene, integrator: str, spp: int) -> tuple[float, float]:
    """Image mean and its standard error (from the per-pixel second moments)."""
    settings = {
        "width": RES,
        "height": RES,
        "max_depth": -1,
        "integrator": integrator,
        "filter": "box",
    }
    b = _native.render_chunk(scene, settings, (0, 0, RES, RES), (0, spp), seed=7)
    assert b["nonfinite_samples"] == 0
    lum = b["radiance"].mean(axis=2)
    lum_sq = b["radiance_sq"].mean(axis=2)
    n = b["weight"]
    pixel_mean = lum / n
    pixel_var = np.maximum(lum_sq / n - pixel_mean**2, 0) / n
    return float(pixel_mean.mean()), float(np.sqrt(pixel_var.sum()) / pixel_mean.size)


@pytest.mark.parametrize("integrator", ["path", "simple"])
@pytest.mark.parametrize(
    "material",
    [
        ("diffuse", {"color": (1, 1, 1)}),
        ("orenNayar", {"color": (1, 1, 1), "sigma": 0.0}),
        ("perfectSpecular", {"color": (1, 1, 1)}),
        ("glass", {"ior": 1.5}),
    ],
    ids=lambda m: m[0],
)
def test_white_furnace(material: tuple[str, dict], integrator: str) -> None:
    # A lossless object under a uniform environment of 1 is invisible: every pixel is 1.
    mean, err = render_mean(furnace(material), integrator, spp=64)
    assert abs(mean - 1.0) < 0.005
    assert abs(mean - 1.0) < 5 * err + 1e-4


@pytest.mark.parametrize("integrator", ["path", "simple"])
@pytest.mark.parametrize("albedo", [0.3, 0.7])
def test_glowing_box_converges_to_geometric_series(albedo: float, integrator: str) -> None:
    # Every wall emits Le and reflects albedo a: radiance is Le (1 + a + a^2 + ...) = Le / (1 - a).
    emission = 0.5
    mean, err = render_mean(glowing_box(albedo, emission), integrator, spp=64)
    expected = emission / (1 - albedo)
    assert abs(mean / expected - 1) < 0.005, (mean, expected, err)

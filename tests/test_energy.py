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


WHITE = ("diffuse", {"color": (1, 1, 1)})
MIRROR = ("perfectSpecular", {"color": (1, 1, 1)})


@pytest.mark.parametrize(
    "mixture",
    [("mix", {"a": 0, "b": 1, "ratio": 0.3}), ("fresnelMix", {"a": 1, "b": 0, "ior": 1.5})],
    ids=lambda m: m[0],
)
def test_lossless_mixtures_are_invisible_in_the_furnace(mixture: tuple[str, dict]) -> None:
    # Diffuse and mirror lobes, both albedo 1, mixed by a constant or by Fresnel: albedo 1.
    mean, err = render_mean(furnace(WHITE, MIRROR, mixture), "path", spp=64)
    assert abs(mean - 1.0) < 0.005, (mean, err)


@pytest.mark.parametrize("integrator", ["path", "simple"])
@pytest.mark.parametrize("albedo", [0.3, 0.7])
def test_glowing_box_converges_to_geometric_series(albedo: float, integrator: str) -> None:
    # Every wall emits Le and reflects albedo a: radiance is Le (1 + a + a^2 + ...) = Le / (1 - a).
    emission = 0.5
    mean, err = render_mean(glowing_box(albedo, emission), integrator, spp=64)
    expected = emission / (1 - albedo)
    assert abs(mean / expected - 1) < 0.005, (mean, expected, err)


def test_shading_normals_never_leak_light_through_an_opaque_surface() -> None:
    # An opaque floor at z = 0 whose vertex normals tilt 70 degrees; the light is above it and the
    # camera below, looking up at its underside. No light may reach the camera's side.
    b = _native.SceneBuilder()
    size = 4.0
    floor = np.array(
        [[-size, -size, 0], [size, -size, 0], [size, size, 0], [-size, size, 0]], np.float32
    )
    tilt = np.radians(70)
    normals = np.array(
        [
            [np.sin(tilt), 0, np.cos(tilt)],
            [-np.sin(tilt), 0, np.cos(tilt)],
            [0, np.sin(tilt), np.cos(tilt)],
            [0, -np.sin(tilt), np.cos(tilt)],
        ],
        np.float32,
    )
    tris = np.array([[0, 1, 2], [0, 2, 3]], np.uint32)
    white = b.add_material("diffuse", {"color": (0.9, 0.9, 0.9)})
    b.add_instance(b.add_mesh(floor, tris, normals), np.eye(4), white)
    light = np.array([[-1, -1, 2], [1, -1, 2], [1, 1, 2], [-1, 1, 2]], np.float32)
    lamp = b.add_material("emitter", {"radiance": (10, 10, 10), "twoSided": True})
    b.add_instance(b.add_mesh(light, tris), np.eye(4), lamp)
    b.set_camera(
        "pinhole", {"pos": (0.3, 0.2, -1.5), "lookAt": (0, 0, 0), "up": (0, 1, 0), "fov": 120}
    )
    scene = b.build()
    for integrator in ("path", "simple"):
        settings = {"width": 32, "height": 32, "max_depth": 8, "integrator": integrator}
        out = _native.render_chunk(scene, settings, (0, 0, 32, 32), (0, 64), seed=5)
        assert out["radiance"].max() == 0.0, integrator

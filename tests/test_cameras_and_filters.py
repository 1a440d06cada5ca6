"""Cameras and pixel filters against what they must produce by construction."""

import numpy as np
import pytest
from analytic_scenes import quads_to_triangles

from fiiray import _native


def emitter_quad_scene(camera: tuple[str, dict], half: float = 0.5) -> _native.Scene:
    """A square emitter of radiance 1 and side 2*half in the plane z = 0, facing +z."""
    b = _native.SceneBuilder()
    corners = np.array(
        [[-half, -half, 0], [half, -half, 0], [half, half, 0], [-half, half, 0]], np.float32
    )
    quad = b.add_mesh(corners, quads_to_triangles([(0, 1, 2, 3)]).astype(np.uint32))
    b.add_instance(quad, np.eye(4), b.add_material("emitter", {"radiance": (1, 1, 1)}))
    b.set_camera(*camera)
    return b.build()


def image(scene: _native.Scene, res: int, spp: int, **settings: object) -> np.ndarray:
    s = {"width": res, "height": res, "max_depth": 1, "filter": "box", **settings}
    b = _native.render_chunk(scene, s, (0, 0, res, res), (0, spp), seed=3)
    return b["radiance"][..., 0] / b["weight"]


def test_orthographic_view_covers_the_exact_fraction_of_the_frame() -> None:
    # View half-height 2: the frame is 4 x 4, the quad 1 x 1, so 1/16 of the image is lit.
    cam = (
        "orthographic",
        {"pos": (0.1, 0.2, 3), "lookAt": (0.1, 0.2, 0), "up": (0, 1, 0), "scale": 2.0},
    )
    img = image(emitter_quad_scene(cam), 64, 16)
    assert img.mean() == pytest.approx(1 / 16, rel=0.01)
    # The quad spans 16 x 16 pixels, unaligned: a 14 x 14 core is lit, all beyond 18 x 18 dark.
    assert (img == 1.0).sum() >= 14 * 14
    assert (img == 0.0).sum() >= 64 * 64 - 18 * 18


def test_pinhole_field_of_view_is_vertical() -> None:
    # fov 90 at distance 1: the frame spans [-1, 1]^2 at z = 0, the quad 1/4 of it per axis pair.
    cam = ("pinhole", {"pos": (0, 0, 1), "lookAt": (0, 0, 0), "up": (0, 1, 0), "fov": 90.0})
    img = image(emitter_quad_scene(cam), 64, 16)
    assert img.mean() == pytest.approx(0.25, rel=0.01)


def test_thin_lens_keeps_the_flux_and_blurs_out_of_focus() -> None:
    base = {"pos": (0, 0, 4), "lookAt": (0, 0, 0), "up": (0, 1, 0), "fov": 30.0}
    lens = {**base, "focalLength": 0.5, "fstop": 1.0}
    pinhole = image(emitter_quad_scene(("pinhole", base), half=0.2), 48, 64)
    focused = image(emitter_quad_scene(("thinlens", {**lens, "focusDistance": 4.0}), 0.2), 48, 64)
    blurred = image(emitter_quad_scene(("thinlens", {**lens, "focusDistance": 1.5}), 0.2), 48, 64)
    # In focus, the lens changes nothing but noise; out of focus the light spreads, same total.
    np.testing.assert_allclose(focused.sum(), pinhole.sum(), rtol=0.02)
    np.testing.assert_allclose(blurred.sum(), pinhole.sum(), rtol=0.03)
    assert (blurred > 0.01).sum() > 1.5 * (pinhole > 0.01).sum()
    assert np.abs(focused - pinhole).mean() < 0.02


@pytest.mark.parametrize("name", ["box", "tent", "gaussian", "mitchell", "blackman-harris"])
def test_every_filter_reproduces_a_constant_image(name: str) -> None:
    # Under a uniform environment every sample is 1; whatever a filter weighs, the image is 1.
    b = _native.SceneBuilder()
    b.set_camera("pinhole", {"pos": (0, 0, 1), "lookAt": (0, 0, 0), "up": (0, 1, 0)})
    b.set_environment((1, 1, 1))
    scene = b.build()
    settings = {"width": 16, "height": 16, "filter": name}
    # Two samples: with negative lobes (Mitchell) a pixel's weight must still be positive.
    low = _native.render_chunk(scene, settings, (0, 0, 16, 16), (0, 2), seed=1)
    assert (low["weight"] > 0).all()
    many = _native.render_chunk(scene, settings, (0, 0, 16, 16), (0, 4096), seed=1)
    img = many["radiance"][..., 0] / many["weight"]
    tolerance = 0.05 if name == "mitchell" else 1e-6
    np.testing.assert_allclose(img.mean(), 1.0, atol=tolerance / 4)
    np.testing.assert_allclose(img, 1.0, atol=tolerance)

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


@pytest.mark.parametrize("kind", ["pinhole", "thinlens", "orthographic"])
def test_lens_shift_moves_the_image_window_for_camera_rays_and_light_paths(kind: str) -> None:
    # The frame spans [-1, 1]^2 at z = 0 (fov 90 at distance 1, or half-height 1); a shift of
    # (0.5, -0.25) image heights moves it to x in [0, 2], y in [-1.5, 0.5]: the unit quad then
    # fills x in [0, 0.5] (a quarter of the width) and y in [-0.5, 0.5] (the top half).
    place = {"pos": (0, 0, 1), "lookAt": (0, 0, 0), "up": (0, 1, 0), "shiftX": 0.5, "shiftY": -0.25}
    own = {
        "pinhole": {"fov": 90.0},
        "thinlens": {"fov": 90.0, "focusDistance": 1.0, "focalLength": 0.01, "fstop": 8.0},
        "orthographic": {"scale": 1.0},
    }[kind]
    scene = emitter_quad_scene((kind, {**place, **own}))
    camera_rays = image(scene, 64, 16)
    assert camera_rays.mean() == pytest.approx(0.125, rel=0.02)
    # Lit: the left quarter of the columns and the top half of the rows (y from 0.5 down to -0.5).
    lit = camera_rays > 0.5
    assert lit[2:30, 2:14].all() and not lit[:, 18:].any() and not lit[34:].any()
    # Light paths reach the camera through connections, which must land in the same window:
    # a floor lit from below the lens by a lamp facing it, by camera rays and by light tracing.
    floor = _native.SceneBuilder()
    quad = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    lamp = (quad * [0.2, 0.2, 0] + [0.3, -0.2, 0.4]).astype(np.float32)
    floor.add_instance(
        floor.add_mesh(quad, quads_to_triangles([(0, 1, 2, 3)]).astype(np.uint32)),
        np.eye(4),
        floor.add_material("diffuse", {"color": (0.8, 0.8, 0.8)}),
    )
    floor.add_instance(  # wound to face down, toward the floor
        floor.add_mesh(lamp, quads_to_triangles([(0, 3, 2, 1)]).astype(np.uint32)),
        np.eye(4),
        floor.add_material("emitter", {"radiance": (5, 5, 5)}),
    )
    floor.set_camera(kind, {**place, **own})
    lit_floor = floor.build()
    by_camera = image(lit_floor, 64, 64, max_depth=2)
    traced = _native.render_chunk(
        lit_floor,
        {"width": 64, "height": 64, "max_depth": 2, "filter": "box", "integrator": "light"},
        (0, 0, 64, 64),
        (0, 256),
        seed=3,
    )
    by_light = traced["splat"][..., 0] / 256
    blocks = lambda a: a.reshape(8, 8, 8, 8).mean(axis=(1, 3))  # noqa: E731
    assert by_camera.mean() > 0.05
    np.testing.assert_allclose(blocks(by_light), blocks(by_camera), atol=0.1 * by_camera.max())

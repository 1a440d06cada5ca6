"""Textured emitters: an emitter material's radiance may be a texture. Camera rays see its
texels, and every way of finding the light (hits, light samples, light paths) agrees."""

from __future__ import annotations

import numpy as np
import pytest
from analytic_scenes import inward_cube
from integrator_agreement import RES, assert_agree

from fiiray import _native

SLIDE = np.array([[4.0, 1.0], [0.5, 2.0]], np.float32)  # radiance texels, row 0 on top


def lamp_room(textured: bool = True, **camera: object) -> _native.Scene:
    """A closed grey box with a 2x2-texel emitter quad in its ceiling, facing down."""
    b = _native.SceneBuilder()
    wall = b.add_material("diffuse", {"color": (0.5, 0.5, 0.5)})
    b.add_instance(b.add_mesh(*inward_cube()), np.eye(4), wall)
    texels = np.repeat(SLIDE[..., None], 3, -1) * np.array([1.0, 0.8, 0.6], np.float32)
    radiance = (
        b.add_texture("image", {"filter": "nearest"}, np.ascontiguousarray(texels))
        if textured
        else (1.875, 1.5, 1.125)  # the texels' mean
    )
    lamp = b.add_material("emitter", {"radiance": radiance})
    # uv (0, 0) at the bottom left of the image: here the quad's -x, -z corner.
    quad = np.array([[-0.5, 0.99, -0.5], [-0.5, 0.99, 0.5], [0.5, 0.99, 0.5], [0.5, 0.99, -0.5]])
    uvs = np.array([[0, 0], [0, 1], [1, 1], [1, 0]], np.float32)
    # Wound to face down (-y), into the room.
    faces = np.array([[0, 2, 1], [0, 3, 2]], np.uint32)
    mesh = b.add_mesh(quad.astype(np.float32), faces, None, uvs)
    b.add_instance(mesh, np.eye(4), lamp)
    view = {"pos": (0, -0.9, 0), "lookAt": (0, 1, 0), "up": (0, 0, 1), "fov": 40, **camera}
    b.set_camera("pinhole", view)
    return b.build(threads=1)


def test_camera_rays_see_the_texels() -> None:
    scene = lamp_room()
    settings = {"width": RES, "height": RES, "max_depth": 1, "filter": "box"}
    out = _native.render_chunk(scene, settings, (0, 0, RES, RES), (0, 4), seed=1)
    red = (out["radiance"] / out["weight"][..., None])[..., 0]
    # Looking up (+y) with +z up: the image's right is +x (u), its top +z (v), and texture row 0
    # is the image's top (uv (0, 0) is the bottom left, as in Blender and Mitsuba).
    quarter = RES // 4
    inner = slice(quarter + 1, 2 * quarter - 1), slice(2 * quarter + 1, 3 * quarter - 1)
    for row, rows in enumerate(inner):
        for col, cols in enumerate(inner):
            np.testing.assert_array_equal(red[rows, cols], SLIDE[row, col])


@pytest.mark.parametrize("candidate", ["simple", "light", "bidir"])
def test_every_integrator_finds_the_same_textured_light(candidate: str) -> None:
    # The camera looks at the floor the lamp lights, and sees the lamp at the top of the frame.
    scene = lamp_room(pos=(0, 0.3, -0.9), lookAt=(0, -1, 0.4), up=(0, 1, 0))
    assert_agree(scene, candidate, spp=32 if candidate != "simple" else 64, path_spp=16)


def test_a_textured_emitter_gives_the_light_of_its_mean_in_total() -> None:
    # Looking down at the floor, which gathers nearly all of the lamp's power, which depends
    # only on the texels' mean: the frame's mean matches that of the lamp of their mean.
    view = {"pos": (0, 0.5, 0), "lookAt": (0, -1, 0), "up": (0, 0, 1), "fov": 120}
    textured, constant = lamp_room(True, **view), lamp_room(False, **view)
    settings = {"width": 16, "height": 16, "max_depth": 2, "filter": "box"}
    means = [
        _native.render_chunk(s, settings, (0, 0, 16, 16), (0, 256), seed=3)
        for s in (textured, constant)
    ]
    images = [m["radiance"] / m["weight"][..., None] for m in means]
    # The lamp is far smaller than its distance to most of the floor; the texel layout still
    # tilts the light, so the frame's mean agrees to a few percent, not exactly.
    ratio = images[0].mean() / images[1].mean()
    assert abs(ratio - 1) < 0.05, ratio


def _texel_red(points: np.ndarray) -> np.ndarray:
    """The red radiance of the lamp's texel over each point (x -> u, z -> v)."""
    col = np.clip(((points[:, 0] + 0.5) * 2).astype(int), 0, 1)
    row = np.clip(((0.5 - points[:, 2]) * 2).astype(int), 0, 1)
    return SLIDE[row, col]


def test_light_samples_and_light_paths_carry_the_texel_they_start_on() -> None:
    scene = lamp_room()
    rng = np.random.default_rng(7)
    refs = np.tile(np.array([[0.1, -0.5, 0.2]], np.float32), (4000, 1))
    dirs, dist, _, radiance = scene.sample_light(refs, rng.random((4000, 3), dtype=np.float32))
    points = refs + dirs * dist[:, None]
    lit = radiance[:, 0] > 0
    assert lit.mean() > 0.99  # the lamp faces the point: every sample reaches it
    np.testing.assert_allclose(radiance[lit, 0], _texel_red(points[lit]), rtol=1e-6)
    emitted = scene.sample_light_emission(rng.random((4000, 6), dtype=np.float32))
    starts = emitted["radiance"][:, 0] > 0
    assert starts.mean() > 0.99
    np.testing.assert_allclose(
        emitted["radiance"][starts, 0], _texel_red(emitted["origins"][starts]), rtol=1e-6
    )
    # Texels are drawn as often as their area says (uniform points), each carrying its own value.
    assert set(np.unique(emitted["radiance"][starts, 0])) == set(SLIDE.ravel())


def test_a_principled_emissive_map_glows_with_its_texels_times_the_strength() -> None:
    b = _native.SceneBuilder()
    texels = np.ascontiguousarray(np.repeat(SLIDE[..., None], 3, -1) / 4)
    emissive = b.add_texture("image", {"filter": "nearest"}, texels)
    material = b.add_material("principled", {"emissionColor": emissive, "emissionStrength": 8.0})
    quad = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    uvs = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float32)
    faces = np.array([[0, 1, 2], [0, 2, 3]], np.uint32)
    b.add_instance(b.add_mesh(quad, faces, None, uvs), np.eye(4), material)
    b.set_camera("orthographic", {"pos": (0, 0, 3), "lookAt": (0, 0, 0), "up": (0, 1, 0)})
    scene = b.build(threads=1)
    settings = {"width": 4, "height": 4, "max_depth": 1, "filter": "box"}
    out = _native.render_chunk(scene, settings, (0, 0, 4, 4), (0, 2), seed=1)
    red = (out["radiance"] / out["weight"][..., None])[..., 0]
    # The 2 x 2 texels fill the view, each over 2 x 2 pixels: radiance = texel x 8.
    np.testing.assert_allclose(red, np.kron(SLIDE * 2, np.ones((2, 2))), rtol=1e-6)

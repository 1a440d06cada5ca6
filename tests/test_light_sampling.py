"""Light sampling: sampled directions follow light_pdf (solid angle), weights are consistent."""

import numpy as np
from chi2 import chi2_test

from fiiray import _native


def two_lights() -> _native.Scene:
    b = _native.SceneBuilder()
    quad = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    quad_tris = np.array([[0, 2, 1], [0, 3, 2]], np.uint32)  # facing -z, towards the origin
    tri = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    bright = b.add_material("emitter", {"radiance": (5, 5, 5)})
    dim = b.add_material("emitter", {"radiance": (1, 2, 3), "twoSided": True})
    m = np.eye(4)
    m[2, 3] = 2
    b.add_instance(b.add_mesh(quad, quad_tris), m, bright)
    m2 = np.array([[0, 0, 1, -1.5], [0, 1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 1]], float)
    b.add_instance(b.add_mesh(tri, np.array([[0, 1, 2]], np.uint32)), m2, dim)
    b.set_camera("pinhole", {"pos": (0, 0, -3), "lookAt": (0, 0, 0), "up": (0, 1, 0)})
    return b.build()


def test_light_sampling_matches_light_pdf() -> None:
    scene = two_lights()
    n = 1_000_000
    ref = np.tile(np.array([[0.1, -0.2, 0.3]], np.float32), (n, 1))
    u = np.random.default_rng(5).random((n, 3), dtype=np.float32)
    dirs, dist, pdf, radiance = scene.sample_light(ref, u)
    assert np.all(pdf > 0) and np.all(np.isfinite(pdf))
    many = np.tile(ref[:1], (24 * 48 * 96 * 96, 1))
    result = chi2_test(dirs, n, lambda d: scene.light_pdf(many, d), subdivisions=96)
    assert result.p_value > 0.01, result
    assert abs(result.pdf_integral - 1) < 2e-3

    # The pdf a sample reports is the pdf light_pdf gives for its direction.
    np.testing.assert_allclose(pdf[:5000], scene.light_pdf(ref[:5000], dirs[:5000]), rtol=2e-3)


def test_one_sided_light_is_dark_behind() -> None:
    scene = two_lights()
    n = 10000
    ref = np.tile(np.array([[0.0, 0.0, 3.0]], np.float32), (n, 1))  # behind the quad light
    u = np.random.default_rng(1).random((n, 3), dtype=np.float32)
    dirs, dist, pdf, radiance = scene.sample_light(ref, u)
    # Samples on the quad see its back: no light, so no sample (zero density and radiance).
    on_quad = pdf == 0
    assert 0.5 < on_quad.mean() < 1
    assert not radiance[on_quad].any()
    # The rest are on the two-sided triangle, lit from either side.
    assert np.all(radiance[~on_quad] > 0)

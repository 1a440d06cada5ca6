"""Metropolis light transport in primary sample space: the chain samples its target density,
pssmlt over path and over bidir converges to the path tracer's image (so a wrong acceptance,
a wrong normalisation or a missing splat weight shows), and chunks are deterministic."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from analytic_scenes import lit_room
from integrator_agreement import assert_estimates_agree, block_estimates, frame_estimate
from scipy import integrate, stats

import fiiray
from fiiray import _native

SCENES = Path(__file__).resolve().parents[1] / "scenes"


def example(name: str):
    return fiiray.load_scene(SCENES / name / f"{name}.xml").native


def _chi_square(values: np.ndarray, density) -> float:
    edges = np.linspace(0, 1, 21)
    observed, _ = np.histogram(values, bins=edges)
    bins = zip(edges[:-1], edges[1:], strict=True)
    expected = np.array([integrate.quad(density, a, b)[0] for a, b in bins])
    expected *= len(values) / expected.sum()
    return float(((observed - expected) ** 2 / expected).sum())


@pytest.mark.parametrize(
    ("large_step", "steps"),
    [(0.3, 300), (1e-6, 8000)],
    ids=["with-large-steps", "small-steps-only"],
)
def test_chains_sample_their_target_density(large_step, steps):
    # 4000 independent chains, each one's last state a draw from the target once mixed: u0's
    # histogram must follow g, and u1 (read only when u0 < 1/2, from another stream) h. An
    # asymmetric perturbation, a rejected proposal left in place, or pending perturbations
    # lost on a coordinate that was not read would each skew one of them.
    states = _native.primary_space_test_chains(11, large_step, 4000, steps)
    u0, u1 = states[:, 0], states[:, 1]
    read = ~np.isnan(u1)
    assert np.array_equal(read, u0 < 0.5)
    limit = stats.chi2.ppf(0.999, 19)
    assert _chi_square(u0, lambda x: 1 + 0.8 * np.cos(2 * np.pi * x)) < limit
    assert _chi_square(u1[read], lambda x: 1 + 0.8 * np.sin(2 * np.pi * x)) < limit


@pytest.mark.parametrize("base", ["path", "bidir"])
@pytest.mark.parametrize("name", ["cornell-box", "cornell-box-mirror-glass"])
def test_pssmlt_converges_to_the_path_tracer(name, base):
    # Block means of 8 independent renders each (64 mutations per pixel) against path tracing.
    scene = example(name)
    assert_estimates_agree(
        block_estimates(scene, "pssmlt", 64, max_depth=-1, pssmlt_integrator=base),
        block_estimates(scene, "path", 256, seed0=100, max_depth=-1),
    )


@pytest.mark.parametrize("camera", ["thinlens", "orthographic"])
def test_pssmlt_agrees_for_every_camera(camera):
    scene = lit_room(camera=camera)
    assert_estimates_agree(
        block_estimates(scene, "pssmlt", 32, pssmlt_integrator="bidir"),
        block_estimates(scene, "path", 32, seed0=100),
    )


def test_pssmlt_agrees_through_glass_and_mirrors():
    assert_estimates_agree(
        block_estimates(lit_room(with_glass=True), "pssmlt", 32, max_depth=8),
        block_estimates(lit_room(with_glass=True), "path", 32, seed0=100, max_depth=8),
    )


def test_pssmlt_with_a_wide_filter_weighs_its_splats_right():
    # A Gaussian filter gathers camera samples from beyond the film's edge: the chains' film
    # reaches that far, while bidir's own splats are normalised per camera sample on the film.
    # Weighing both alike brightened the frame by about the margin's area (10% on the 32x32
    # Cornell box).
    scene = example("cornell-box")
    wide = {"filter": "gaussian", "max_depth": -1}
    mlt = frame_estimate(scene, "pssmlt", 64, pssmlt_integrator="bidir", **wide)
    path = frame_estimate(scene, "path", 256, seed0=100, **wide)
    z = (mlt[0] - path[0]) / np.sqrt(mlt[1] + path[1])
    assert abs(mlt[0] / path[0] - 1) < 0.01 and abs(z) < 4, (mlt, path, z)


def _chunk(scene, samples=(0, 4), threads=0, **settings):
    s = {"width": 16, "height": 12, "integrator": "pssmlt", "seed": 5, **settings}
    return fiiray.render_chunk(scene, s, samples=samples, threads=threads)


def test_chunks_are_deterministic_on_any_number_of_threads():
    scene = example("cornell-box")
    one = _chunk(scene, threads=1, pssmlt_integrator="bidir")
    two = _chunk(scene, threads=2, pssmlt_integrator="bidir")
    again = _chunk(scene, threads=2, pssmlt_integrator="bidir")
    # Chains land on threads in any order: the float64 sums agree to their rounding.
    np.testing.assert_allclose(one.splat, two.splat, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(two.splat, again.splat, rtol=1e-9, atol=1e-12)
    assert one.brightness == two.brightness == again.brightness
    assert one.brightness[1] >= 16 * 64  # the pool: at least 64 uniform points per chain
    # Another sample range runs other chains; another seed too.
    assert not np.allclose(_chunk(scene, samples=(4, 4)).splat, two.splat)
    assert not np.allclose(_chunk(scene, seed=6).splat, _chunk(scene).splat)


def test_passes_add_up_with_their_brightness():
    scene = example("cornell-box")
    a, b = _chunk(scene, samples=(0, 2)), _chunk(scene, samples=(2, 3))
    both = a.accumulate(b)
    assert both.brightness == (a.brightness[0] + b.brightness[0], a.brightness[1] + b.brightness[1])
    mean = both.brightness[0] / both.brightness[1]
    np.testing.assert_allclose(both.image(), (a.splat + b.splat) * mean / 5, rtol=1e-6)


def test_pssmlt_refuses_what_it_cannot_do():
    scene = example("cornell-box")
    with pytest.raises(ValueError, match=r"whole frames.*progressive"):
        fiiray.render_chunk(
            scene, {"width": 16, "height": 12, "integrator": "pssmlt"}, rect=(0, 0, 8, 12)
        )
    with pytest.raises(ValueError, match="pssmlt_large_step"):
        fiiray.RenderSettings(integrator="pssmlt", pssmlt_large_step=0)
    with pytest.raises(ValueError, match="pssmlt_integrator"):
        fiiray.RenderSettings(integrator="pssmlt", pssmlt_integrator="pssmlt")

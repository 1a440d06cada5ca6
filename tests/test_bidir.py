"""Bidirectional path tracing: agrees with path tracing on every camera, on smooth shading and
through mirrors and glass; each strategy alone is unbiased for its path length; the weighted
strategies of a path length add up to exactly that length's light."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from analytic_scenes import lit_room, smooth_room
from integrator_agreement import (
    assert_agree,
    assert_estimates_agree,
    block_estimates,
    frame_estimate,
)

import fiiray

SCENES = Path(__file__).resolve().parents[1] / "scenes"


def example(name: str):
    return fiiray.load_scene(SCENES / name / f"{name}.xml").native


@pytest.mark.parametrize("camera", ["pinhole", "thinlens", "orthographic"])
def test_bidir_agrees_with_path_tracing_for_every_camera(camera):
    assert_agree(lit_room(camera=camera), candidate="bidir", spp=16)


def test_bidir_agrees_on_smooth_shaded_meshes():
    assert_agree(smooth_room(), candidate="bidir", spp=16)


@pytest.mark.parametrize("name", ["cornell-box", "cornell-box-mirror-glass"])
def test_bidir_agrees_on_the_example_scenes(name):
    # The light is in view: its edges need enough samples for the variance estimates to hold.
    assert_agree(example(name), candidate="bidir", spp=64, path_spp=256, max_depth=-1)


def test_bidir_agrees_through_glass_and_mirrors():
    assert_agree(lit_room(with_glass=True), candidate="bidir", spp=16, max_depth=8)


def _length_contribution(scene, length: int, estimate=block_estimates):
    """The path tracer's estimate of the light arriving over paths of exactly `length`
    segments: depth `length` minus depth `length - 1`."""
    full = estimate(scene, "path", 64, seed0=200, max_depth=length)
    shorter = estimate(scene, "path", 64, seed0=400, max_depth=length - 1)
    return full[0] - shorter[0], full[1] + shorter[1]


@pytest.mark.parametrize("length", [2, 3, 4])
def test_each_unweighted_strategy_is_unbiased_for_its_path_length(length):
    # A diffuse room: every strategy can make every path, so each one alone estimates the
    # same light. A wrong density or a missing geometry term in one strategy shows here. Alone,
    # strategies are noisy (hitting the small light by chance), so whole-frame means are
    # compared, with z-scores from the spread of independent renders where that spread is
    # finite; an inner connection (s >= 2, t >= 2) alone has infinite variance (its 1 / d^2
    # near corners), so only its mean is held to the tolerance.
    scene = lit_room()
    mean, variance = _length_contribution(scene, length, frame_estimate)
    for s in range(length + 1):
        t = length + 1 - s
        m, v = frame_estimate(
            scene,
            "bidir",
            256,
            seed0=10 * s,
            max_depth=length,
            strategy_s=s,
            strategy_t=t,
            strategy_weighted=0,
        )
        assert abs(m / mean - 1) < 0.03, ((s, t), m, mean)
        if s <= 1 or t == 1:
            z = (m - mean) / np.sqrt(v + variance)
            assert abs(z) < 4, ((s, t), m, mean, z)


@pytest.mark.parametrize("scene_name", ["lit_room", "glass_room"])
def test_weighted_strategies_add_up_to_their_path_length(scene_name):
    # The MIS weights of all strategies that can make a path sum to one, including paths
    # through specular vertices, where some strategies cannot make it at all.
    scene = lit_room(with_glass=scene_name == "glass_room")
    length = 4
    reference = _length_contribution(scene, length)
    parts = [
        block_estimates(
            scene,
            "bidir",
            32,
            seed0=300 + 10 * s,
            max_depth=length,
            strategy_s=s,
            strategy_t=length + 1 - s,
        )
        for s in range(length + 1)
    ]
    total = (sum(p[0] for p in parts), sum(p[1] for p in parts))
    assert_estimates_agree(total, reference)


def test_strategy_settings_are_checked():
    with pytest.raises(ValueError, match="bidir"):
        fiiray.RenderSettings(integrator="path", strategy=(1, 2))
    with pytest.raises(ValueError, match="s >= 0"):
        fiiray.RenderSettings(integrator="bidir", strategy=(1, 0))


def test_no_nan_and_no_negative_values_in_bidir_images():
    scene = lit_room(with_glass=True)
    b = fiiray.render_chunk(
        scene, {"width": 24, "height": 24, "spp": 8, "integrator": "bidir", "max_depth": -1}
    )
    assert b.nonfinite_samples == 0
    img = b.image()
    assert np.isfinite(img).all() and (img >= 0).all()


def test_splats_are_filtered_like_camera_samples():
    # With a Gaussian pixel filter, camera connections (t = 1) must spread over the pixels the
    # filter covers, as the camera's own samples do, or pixels along the light's edge differ.
    assert_agree(example("cornell-box"), candidate="bidir", spp=64, path_spp=256, filter="gaussian")


@pytest.mark.parametrize(
    "scene_name", ["room", "glass_room", "thinlens", "orthographic", "smooth", "mirror_glass"]
)
def test_mis_weights_of_every_path_sum_to_one(scene_name):
    # Full paths from real subpath connections (specular vertices included); for each one the
    # weights of all strategies able to make it, computed as the integrator computes them.
    from fiiray import _native

    scene = {
        "room": lambda: lit_room(),
        "glass_room": lambda: lit_room(with_glass=True),
        "thinlens": lambda: lit_room(camera="thinlens"),
        "orthographic": lambda: lit_room(camera="orthographic"),
        "smooth": smooth_room,
        "mirror_glass": lambda: example("cornell-box-mirror-glass"),
    }[scene_name]()
    sums = _native.bidir_mis_weight_sums(scene, 32, 32, 8, 2000, 1)
    assert len(sums) > 5000
    np.testing.assert_allclose(sums, 1.0, atol=1e-4)


def test_strategy_images_add_up_to_the_image():
    # Same seed and samples: each strategy image holds exactly its share of the same paths.
    scene = lit_room(with_glass=True)
    settings = {"width": 16, "height": 16, "spp": 4, "integrator": "bidir", "max_depth": 3}
    whole = fiiray.render_chunk(scene, settings).image()
    parts = sum(
        fiiray.render_chunk(scene, {**settings, "strategy": (s, length + 1 - s)}).image()
        for length in range(1, 4)
        for s in range(length + 1)
    )
    np.testing.assert_allclose(parts, whole, rtol=1e-4, atol=1e-6)

"""The light BVH: its choice of light follows the probabilities it reports, they sum to one,
every light that can light a point can be chosen there, and renders with it agree with
power-proportional selection (only their noise differs)."""

from __future__ import annotations

import numpy as np
import pytest
from integrator_agreement import assert_estimates_agree, block_estimates
from scene_factory import quad
from scipy import stats

from fiiray import _native


def lamp_room(
    seed: int = 4, lamps: int = 60, walls: bool = True, sky: bool = True
) -> _native.Scene:
    """A floor and a back wall under a grid of small emissive squares of random sizes and
    colours (some facing down, some up, some two-sided), plus point and spot lamps and a dim
    environment."""
    rng = np.random.default_rng(seed)
    b = _native.SceneBuilder()
    b.set_camera(
        "pinhole", {"pos": (0, -4.5, 1.5), "lookAt": (0, 0, 1), "up": (0, 0, 1), "fov": 70}
    )
    wall = b.add_material("diffuse", {"color": (0.6, 0.6, 0.6)})
    if walls:
        floor = quad([(-5, -5, 0), (5, -5, 0), (5, 5, 0), (-5, 5, 0)])
        b.add_instance(b.add_mesh(*floor), np.eye(4), wall)
        back = quad([(-5, 5, 0), (5, 5, 0), (5, 5, 3), (-5, 5, 3)])
        b.add_instance(b.add_mesh(*back), np.eye(4), wall)
    down = b.add_mesh(*quad([(-0.5, -0.5, 0), (-0.5, 0.5, 0), (0.5, 0.5, 0), (0.5, -0.5, 0)]))
    side = int(np.ceil(np.sqrt(lamps)))
    spacing = 9.0 / side  # wider than the largest lamp: no two overlap
    for k in range(lamps):
        m = np.eye(4)
        m[:3, :3] *= rng.uniform(0.05, 0.3)
        m[:3, 3] = (-4.5 + spacing * (k % side + 0.5), -4.5 + spacing * (k // side + 0.5), 2.9)
        if rng.random() < 0.2:
            m[:3, :3] = m[:3, :3] @ np.diag([1.0, -1.0, -1.0])  # facing up, into the dark
        params = {"radiance": tuple(rng.uniform(0.5, 8.0, 3)), "twoSided": bool(rng.random() < 0.2)}
        b.add_instance(down, m, b.add_material("emitter", params))
    b.add_light("point", {"position": (2.0, 1.0, 2.0), "intensity": (3, 2, 1)})
    b.add_light(
        "spot",
        {
            "position": (-2, 0, 2.8),
            "target": (-2, 0, 0),
            "cutoffAngle": 25.0,
            "intensity": (9, 9, 9),
        },
    )
    if sky:
        b.set_environment((0.05, 0.05, 0.08))
    return b.build()


POINTS = [
    ((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)),  # on the floor
    ((3.0, -2.0, 0.0), (0.0, 0.0, 1.0)),
    ((-1.0, 5.0, 1.5), (0.0, -1.0, 0.0)),  # on the back wall
    ((1.0, 1.0, 1.0), (0.0, 0.0, 0.0)),  # no surface
]


@pytest.mark.parametrize("p,n", POINTS)
def test_choices_follow_the_reported_probabilities(p: tuple, n: tuple) -> None:
    scene = lamp_room()
    u = np.random.default_rng(1).random(400_000)
    chosen, pmf, every = scene.choose_lights(p, n, u)
    # Where a whole subtree can contribute nothing, the descent ends without a light: the
    # probabilities then add up to the chance of getting one.
    valid = chosen >= 0
    assert every.sum() <= 1 + 1e-5
    assert abs(valid.mean() - every.sum()) < 3e-3
    # A choice reports the probability pmf() gives its light.
    np.testing.assert_allclose(pmf[valid], every[chosen[valid]], rtol=1e-5)
    # The frequencies match the probabilities (chi-square over the lights, pooled below 5).
    counts = np.bincount(chosen[valid], minlength=len(every)).astype(float)
    expected = every * len(u)
    big = expected >= 5
    obs = np.append(counts[big], counts[~big].sum() + (~valid).sum())
    exp = np.append(expected[big], expected[~big].sum() + len(u) * (1 - every.sum()))
    keep = exp > 0
    obs, exp = obs[keep], exp[keep].astype(np.float64)
    exp *= obs.sum() / exp.sum()
    statistic = float(np.sum((obs - exp) ** 2 / exp))
    assert stats.chi2.sf(statistic, len(obs) - 1) > 0.01 / len(POINTS)


def test_lights_behind_a_surface_or_facing_away_are_not_chosen_but_visible_ones_are() -> None:
    scene = lamp_room()
    _, _, below = scene.choose_lights((0.0, 0.0, 3.5), (0.0, 0.0, 1.0), np.zeros(1))
    _, _, power = scene.choose_lights((0.0, 0.0, 3.5), (0.0, 0.0, 1.0), np.zeros(1), bvh=False)
    _, _, floor = scene.choose_lights((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), np.zeros(1))
    # Above the ceiling, facing up, only the up-facing and two-sided lamps (and the unbounded
    # environment) can be seen: far less probability goes to the rest than power would give.
    assert (floor > 0).sum() > 0.7 * (power > 0).sum()
    # The environment, the last light, is chosen beside the BVH: compare the BVH's lights.
    in_bvh = slice(0, -1)
    assert (
        np.corrcoef(below[in_bvh], power[in_bvh])[0, 1]
        < np.corrcoef(floor[in_bvh], power[in_bvh])[0, 1]
    )


def test_the_density_of_a_sample_is_the_one_mis_uses_for_its_direction() -> None:
    # Next-event estimation reports pmf * pdf for its sample; a BSDF sample reaching the same
    # light point must be weighted with the same density, from the same BVH descent. (The
    # choice itself is tested above, the density on each triangle in test_light_sampling.)
    # light_pdf gives the density of the first light a direction meets: nothing may hide one
    # (the lamps would hide the sky).
    scene = lamp_room(walls=False, sky=False)
    n = 100_000
    ref = np.tile(np.array([[0.5, 0.3, 0.01]], np.float32), (n, 1))
    normals = np.tile(np.array([[0.0, 0.0, 1.0]], np.float32), (n, 1))
    u = np.random.default_rng(9).random((n, 3), dtype=np.float32)
    dirs, dist, pdf, _ = scene.sample_light(ref, u, normals)
    on_lamp = (pdf > 0) & (np.abs(ref[:, 2] + dirs[:, 2] * dist - 2.9) < 1e-3)
    assert on_lamp.mean() > 0.5
    np.testing.assert_allclose(
        scene.light_pdf(ref, dirs, normals)[on_lamp], pdf[on_lamp], rtol=1e-4
    )


@pytest.mark.parametrize("integrator", ["path", "pssmlt"])
def test_renders_with_the_bvh_agree_with_power_selection(integrator: str) -> None:
    scene = lamp_room()
    spp = 16 if integrator == "path" else 64
    assert_estimates_agree(
        block_estimates(scene, integrator, spp, max_depth=3, light_sampler="bvh"),
        block_estimates(scene, integrator, spp, seed0=50, max_depth=3, light_sampler="power"),
        tolerance=0.03,
    )


def test_the_bvh_has_less_noise_than_power_selection_in_a_many_light_room() -> None:
    scene = lamp_room(lamps=150)
    _, var_bvh = block_estimates(scene, "path", 8, max_depth=2, light_sampler="bvh")
    _, var_power = block_estimates(scene, "path", 8, seed0=50, max_depth=2, light_sampler="power")
    assert var_bvh.mean() < 0.7 * var_power.mean()


def test_unknown_light_sampler_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown light sampler 'tree'"):
        _native.render_chunk(
            lamp_room(lamps=2),
            {"width": 4, "height": 4, "light_sampler": "tree"},
            (0, 0, 4, 4),
            (0, 1),
        )

"""Integrators agree with each other, and any split of a frame renders the same samples."""

from pathlib import Path

import numpy as np
import pytest
from analytic_scenes import lit_room
from scipy import stats

import fiiray
from fiiray import _native

REPO = Path(__file__).resolve().parents[1]
RES = 32
BLOCK = 4  # pixels per side of the blocks compared


def render(scene: _native.Scene, integrator: str, spp: int, seed: int) -> dict:
    settings = {"width": RES, "height": RES, "max_depth": 6, "integrator": integrator}
    return _native.render_chunk(scene, settings, (0, 0, RES, RES), (0, spp), seed=seed)


def block_stats(b: dict) -> tuple[np.ndarray, np.ndarray]:
    """Per-block, per-channel mean radiance and the variance of that mean."""
    k = RES // BLOCK

    def blocks(a: np.ndarray) -> np.ndarray:
        return a.reshape(k, BLOCK, k, BLOCK, *a.shape[2:]).sum(axis=(1, 3))

    n = blocks(b["weight"])[..., None]
    mean = blocks(b["radiance"]) / n
    var = (blocks(b["radiance_sq"]) / n - mean**2) / n
    return mean, var


@pytest.mark.parametrize("with_glass", [False, True], ids=["diffuse", "mirror-glass"])
def test_simple_and_path_agree(with_glass: bool) -> None:
    scene = lit_room(with_glass)
    m_path, v_path = block_stats(render(scene, "path", 256, seed=1))
    m_simple, v_simple = block_stats(render(scene, "simple", 1024, seed=2))
    z = (m_path - m_simple) / np.sqrt(v_path + v_simple + 1e-12)
    # Two-sided test over all blocks and channels with a Sidak-corrected threshold.
    p = 2 * stats.norm.sf(np.abs(z))
    alpha = 1 - (1 - 0.01) ** (1 / z.size)
    assert p.min() > alpha, (z.min(), z.max())
    # And the image means agree closely (a small bias in many blocks shows here).
    assert abs(m_path.mean() / m_simple.mean() - 1) < 0.02


def test_tiles_and_sample_ranges_render_the_same_frame() -> None:
    scene = lit_room(with_glass=True)
    settings = {"width": RES, "height": RES, "max_depth": 6, "integrator": "path"}
    whole = _native.render_chunk(scene, settings, (0, 0, RES, RES), (0, 16), seed=9, threads=2)

    tiled = np.zeros_like(whole["radiance"])
    for y0 in range(0, RES, 12):
        for x0 in range(0, RES, 10):
            rect = (x0, y0, min(x0 + 10, RES), min(y0 + 12, RES))
            t = _native.render_chunk(scene, settings, rect, (0, 16), seed=9, threads=1)
            tiled[rect[1] : rect[3], rect[0] : rect[2]] = t["radiance"]
    np.testing.assert_array_equal(tiled, whole["radiance"])

    ranges = sum(
        _native.render_chunk(scene, settings, (0, 0, RES, RES), (first, count), seed=9)["radiance"]
        for first, count in [(0, 5), (5, 1), (6, 10)]
    )
    np.testing.assert_allclose(ranges, whole["radiance"], rtol=1e-12, atol=1e-300)

    other_seed = _native.render_chunk(scene, settings, (0, 0, RES, RES), (0, 16), seed=10)
    assert not np.array_equal(other_seed["radiance"], whole["radiance"])


def test_max_depth_counts_path_segments() -> None:
    scene = lit_room()
    settings = {"width": 16, "height": 16, "integrator": "path"}
    rect, samples = (0, 0, 16, 16), (0, 16)
    zero = _native.render_chunk(scene, {**settings, "max_depth": 0}, rect, samples)
    assert not zero["radiance"].any()
    # Depth 1 sees only emitters: every lit pixel has exactly the light's colour (12, 12, 10).
    direct_only = _native.render_chunk(scene, {**settings, "max_depth": 1}, rect, samples)
    lit = direct_only["radiance"][..., 0] > 0
    assert lit.any() and not lit.all()
    np.testing.assert_allclose(
        direct_only["radiance"][lit][:, 2] / direct_only["radiance"][lit][:, 0], 10 / 12, rtol=1e-5
    )
    two = _native.render_chunk(scene, {**settings, "max_depth": 2}, rect, samples)
    three = _native.render_chunk(scene, {**settings, "max_depth": 3}, rect, samples)
    assert 0 < two["radiance"].sum() < three["radiance"].sum()


def test_simple_and_path_agree_on_the_cornell_box_scene() -> None:
    # The example scene itself, as a user renders it (independent sampler: honest variances).
    scene = fiiray.load_scene(REPO / "scenes" / "cornell-box" / "cornell-box.xml").native
    settings = {"width": RES, "height": RES, "max_depth": 8, "sampler": "independent"}

    def run(integrator: str, spp: int, seed: int) -> dict:
        return _native.render_chunk(
            scene, {**settings, "integrator": integrator}, (0, 0, RES, RES), (0, spp), seed=seed
        )

    m_path, v_path = block_stats(run("path", 256, 3))
    m_simple, v_simple = block_stats(run("simple", 2048, 4))
    z = (m_path - m_simple) / np.sqrt(v_path + v_simple + 1e-12)
    p = 2 * stats.norm.sf(np.abs(z))
    assert p.min() > 1 - (1 - 0.01) ** (1 / z.size), (z.min(), z.max())
    assert abs(m_path.mean() / m_simple.mean() - 1) < 0.02

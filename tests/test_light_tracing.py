"""The light tracer agrees with the path tracer, splats add up across chunks, and the camera
connections of every camera model are normalised like their rays."""

import numpy as np
import pytest
from analytic_scenes import lit_room, smooth_room
from scipy import stats

from fiiray import _native

RES = 24
BLOCK = 4


def frame(scene: _native.Scene, integrator: str, spp: int, seed: int, **settings: object) -> dict:
    s = {
        "width": RES,
        "height": RES,
        "max_depth": 5,
        "filter": "box",
        "integrator": integrator,
        **settings,
    }
    return _native.render_chunk(scene, s, (0, 0, RES, RES), (0, spp), seed=seed)


def image(b: dict, spp: int) -> np.ndarray:
    img = b["radiance"] / b["weight"][..., None]
    return img + b["splat"] / spp if "splat" in b else img


def blocks(a: np.ndarray) -> np.ndarray:
    k = RES // BLOCK
    return a.reshape(k, BLOCK, k, BLOCK, 3).mean(axis=(1, 3))


def assert_agree(scene: _native.Scene, **settings: object) -> None:
    """Block means of `light` and `path` agree by z-tests whose variances come from eight
    independent renders of each (so they hold for splatted estimates too)."""
    runs = 8
    means, variances = {}, {}
    for integrator, spp in (("path", 32), ("light", 64)):
        renders = np.stack(
            [
                blocks(image(frame(scene, integrator, spp, seed, **settings), spp))
                for seed in range(runs)
            ]
        )
        means[integrator] = renders.mean(axis=0)
        variances[integrator] = renders.var(axis=0, ddof=1) / runs + 1e-12
    z = (means["light"] - means["path"]) / np.sqrt(variances["light"] + variances["path"])
    # z follows roughly Student's t with 7 degrees of freedom: E[z^2] = 1.4. A bias of a few
    # percent in many blocks drives the mean square far higher.
    assert np.mean(z**2) < 2.5, np.mean(z**2)
    ratio = means["light"].mean() / means["path"].mean()
    assert abs(ratio - 1) < 0.02, ratio


def test_light_tracing_agrees_with_path_tracing_in_a_diffuse_room() -> None:
    assert_agree(lit_room())


def test_light_tracing_agrees_through_a_thin_lens() -> None:
    assert_agree(lit_room(camera="thinlens"))


def test_light_tracing_agrees_on_smooth_shaded_meshes() -> None:
    # Vertex normals: without the adjoint shading-normal correction light tracing is biased.
    assert_agree(smooth_room())


def test_splats_of_tiles_and_sample_ranges_add_up_to_the_frame() -> None:
    scene = lit_room()
    settings = {"width": RES, "height": RES, "max_depth": 5, "integrator": "light"}
    whole = _native.render_chunk(scene, settings, (0, 0, RES, RES), (0, 8), seed=4)
    parts = [
        _native.render_chunk(scene, settings, rect, samples, seed=4)
        for rect in [(0, 0, RES, 10), (0, 10, RES, RES)]
        for samples in [(0, 3), (3, 5)]
    ]
    np.testing.assert_allclose(sum(p["splat"] for p in parts), whole["splat"], rtol=1e-9)
    assert whole["splat"].sum() > 0


@pytest.mark.parametrize("camera", ["pinhole", "thinlens", "orthographic"])
def test_directly_seen_emitter_matches_camera_rays(camera: str) -> None:
    # Depth 1: only the light seen directly. Its splatted image equals the camera rays' image.
    scene = lit_room(camera=camera, light_in_view=True)
    path = image(frame(scene, "path", 64, 1, max_depth=1), 64)
    light = image(frame(scene, "light", 4096, 1, max_depth=1), 4096)
    assert path.sum() > 0
    np.testing.assert_allclose(light.sum(), path.sum(), rtol=0.02)
    assert stats.pearsonr(light.ravel(), path.ravel())[0] > 0.95

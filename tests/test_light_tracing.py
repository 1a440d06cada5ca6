"""The light tracer agrees with the path tracer, splats add up across chunks, and the camera
connections of every camera model are normalised like their rays."""

import numpy as np
import pytest
from analytic_scenes import lit_room, smooth_room
from integrator_agreement import RES, assert_agree, frame, image
from scipy import stats

from fiiray import _native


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

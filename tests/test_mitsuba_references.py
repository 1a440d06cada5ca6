"""Mitsuba 3's own render test on the shared scenes (``../shared/mitsuba-tests``): each scene
is imported, rendered with Mitsuba's sample budget (2e6 / pixels spp, fixed seed, 2 threads)
and z-tested per pixel channel in CIE XYZ against the converged reference and its variance
(Sidak-corrected alpha = 0.01; pass when >= 99.75% of the pixel channels pass).

Scenes fiiRay cannot import yet must be refused with a SceneError naming what is missing;
scenes that import but do not pass yet are strict xfails with the reason, so a fix shows up.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from mitsuba_ztest import SAMPLE_BUDGET, mitsuba_tests_folder, reference_paths, z_test

import fiiray

SHARED = mitsuba_tests_folder()

PASSING = (
    "bsdf_spheres/test_arealight_path.xml",
    "bsdf_spheres/test_constant_path.xml",
    "bsdf_spheres/test_envmap_path.xml",
    "bsdf_spheres/test_pointlight_path.xml",
    "bsdf_spheres/test_roughdielectric_path.xml",
    "bsdf_spheres/test_roughplastic_linear_path.xml",
    "bsdf_spheres/test_textured_diffuse_path.xml",
    "infinite_mirrors/scene_path.xml",
    "instancing/test_instancing_path.xml",
    "orthographic_sensor/test_orthographic_path.xml",
    "spot_light/test_spot_direct.xml",
    "mesh_attributes/test_mesh_attributes_3_vertex_direct.xml",
)
_SILHOUETTE = (
    "near the sphere's silhouette the camera sees points whose interpolated normal faces away "
    "while the mapped normal faces it: Mitsuba shades them, fiiRay's integrators end such paths "
    "(the guard that keeps smooth shading normals from leaking light); 97.99% of pixel channels"
)
# Import but do not pass yet: (scene, reason).
DIFFERING = {
    "bsdf_spheres/test_normalmap_path.xml": _SILHOUETTE,
}


def test_shared_data_is_there() -> None:
    if not (SHARED / "tests" / "scenes").is_dir():
        pytest.fail(
            f"the shared Mitsuba test data is missing: expected {SHARED} (the folder 'shared' "
            "beside the repository, see ../shared/mitsuba-tests/README.md)"
        )
    listed = set(PASSING) | set(DIFFERING)
    found = {
        path.relative_to(SHARED / "tests" / "scenes").as_posix()
        for path in (SHARED / "tests" / "scenes").glob("*/*.xml")
    }
    assert found == listed, "every shared scene is listed here once"


def _render_and_test(relative: str) -> None:
    if not SHARED.is_dir():
        pytest.fail(f"the shared Mitsuba test data is missing: expected {SHARED}")
    scene_file = SHARED / "tests" / "scenes" / relative
    scene = fiiray.load_scene(scene_file, root=SHARED)
    settings = scene.settings
    spp = SAMPLE_BUDGET // (settings.width * settings.height)
    image = fiiray.render(scene, spp=spp, seed=7, threads=2)
    reference, variance = reference_paths(Path(scene_file))
    result = z_test(image, reference, variance, spp)
    assert result.passed, f"{relative}: {result}"


@pytest.mark.parametrize("relative", PASSING)
def test_scene_passes_mitsubas_render_test(relative: str) -> None:
    _render_and_test(relative)


@pytest.mark.parametrize("relative", sorted(DIFFERING))
def test_scene_not_passing_yet(relative: str) -> None:
    try:
        _render_and_test(relative)
    except AssertionError:
        pytest.xfail(DIFFERING[relative])
    pytest.fail(f"{relative} passes now: move it to PASSING")

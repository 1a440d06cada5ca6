"""The radiance clamp: off by default and then without effect; when set, no sample adds more than
it to the film (camera estimates and light-tracing splats alike), on every integrator."""

from __future__ import annotations

import numpy as np
import OpenImageIO as oiio
import pytest
from analytic_scenes import lit_room
from app_harness import AUTH, client_for, upload
from cli_runner import run_cli

from fiiray import _native
from fiiray.render import render_chunk
from fiiray.settings import RenderSettings

RES = 20
SPP = 16


@pytest.fixture(scope="module")
def glass_room() -> _native.Scene:
    # Light through the glass sphere makes caustics: the rare bright samples a clamp is for.
    return lit_room(with_glass=True)


def _render(scene: _native.Scene, integrator: str, **extra: object) -> dict[str, np.ndarray]:
    settings: dict[str, object] = {
        "width": RES,
        "height": RES,
        "max_depth": 8,
        "integrator": integrator,
        "filter": "box",
        **extra,
    }
    if integrator == "pssmlt":
        settings["pssmlt_chains"] = 4
    return _native.render_chunk(scene, settings, (0, 0, RES, RES), (0, SPP), seed=5, threads=1)


def _image(scene: _native.Scene, integrator: str, **extra: object) -> np.ndarray:
    settings = {"width": RES, "height": RES, "spp": SPP, "integrator": integrator, **extra}
    if integrator == "pssmlt":
        settings["pssmlt_chains"] = 4
    return render_chunk(scene, settings, seed=5, threads=2).image()


def test_every_camera_sample_is_clamped(glass_room: _native.Scene) -> None:
    free = _render(glass_room, "path")
    limit = 2.0
    clamped = _render(glass_room, "path", clamp=limit)
    # With a box filter a pixel is the plain mean of its samples, and each sample's square is
    # in radiance_sq: none may pass the limit, while unclamped some do.
    assert (free["radiance_sq"] > SPP * limit**2).any()
    assert (clamped["radiance_sq"] <= SPP * limit**2 * (1 + 1e-6)).all()
    assert (clamped["radiance"] / clamped["weight"][..., None]).max() <= limit * (1 + 1e-6)
    # Pixels whose samples all stay below the limit (their squares sum to less than its square)
    # are untouched, bit for bit.
    dark = free["radiance_sq"].max(axis=2) < limit**2
    assert dark.sum() > RES * RES // 4
    np.testing.assert_array_equal(clamped["radiance"][dark], free["radiance"][dark])


@pytest.mark.parametrize("integrator", ["path", "simple", "light", "bidir", "pssmlt"])
def test_a_clamp_above_every_sample_changes_nothing(
    glass_room: _native.Scene, integrator: str
) -> None:
    free = _render(glass_room, integrator)
    high = _render(glass_room, integrator, clamp=1e30)
    for key in ("radiance", "radiance_sq", "splat"):
        if key in free:
            np.testing.assert_array_equal(free[key], high[key], err_msg=key)


@pytest.mark.parametrize("integrator", ["path", "light", "bidir", "pssmlt"])
def test_a_lower_clamp_takes_more_energy_on_every_integrator(
    glass_room: _native.Scene, integrator: str
) -> None:
    free = _image(glass_room, integrator)
    low = _image(glass_room, integrator, clamp=0.05)
    lower = _image(glass_room, integrator, clamp=0.01)
    # Clamping lowers the image's energy, more the lower the clamp (every integrator, splats too).
    assert lower.sum() < low.sum() < 0.9 * free.sum()
    assert lower.sum() > 0


@pytest.mark.parametrize("bad", [-1.0, float("nan"), float("inf"), True, "bright"])
def test_a_bad_clamp_is_refused(bad: object) -> None:
    with pytest.raises(ValueError, match="clamp"):
        RenderSettings(clamp=bad)  # type: ignore[arg-type]


def test_the_clamp_reaches_the_native_settings_and_marks_the_image_biased() -> None:
    assert "clamp" not in RenderSettings().to_native() and not RenderSettings().biased
    clamped = RenderSettings(clamp=4)
    assert clamped.to_native()["clamp"] == 4.0 and clamped.biased
    with pytest.raises(ValueError, match="clamp"):
        _native.render_chunk(
            lit_room(), {"width": 4, "height": 4, "clamp": -2}, (0, 0, 4, 4), (0, 1), seed=0
        )


def test_a_farm_job_carries_its_clamp_to_the_workers(tmp_path, redis_url) -> None:
    with client_for(tmp_path, redis_url) as client:
        body = {"scene_id": upload(client), "width": 8, "height": 8, "stop": {"spp": 1}}
        plain = client.post("/api/v1/jobs", json=body, headers=AUTH).json()
        clamped = client.post("/api/v1/jobs", json={**body, "clamp": 3}, headers=AUTH).json()
    # The job's settings are what its chunks send to the native renderer.
    assert plain["settings"]["clamp"] == 0 and not plain["biased"]
    assert clamped["settings"]["clamp"] == 3.0 and clamped["biased"]


def test_a_clamped_render_says_so_in_its_files(tmp_path) -> None:
    scene = "scenes/cornell-box/cornell-box.xml"
    common = ["--resolution", "8x6", "--spp", "1", "-q"]
    clamped, plain = tmp_path / "clamped.exr", tmp_path / "plain.exr"
    assert run_cli("render", scene, "-o", str(clamped), "--clamp", "2", *common).returncode == 0
    assert run_cli("render", scene, "-o", str(plain), *common).returncode == 0
    specs = {}
    for path in (clamped, plain):
        image = oiio.ImageInput.open(str(path))
        specs[path] = image.spec()
        image.close()
    assert specs[clamped].get_int_attribute("fiiray:biased") == 1
    assert specs[clamped].get_float_attribute("fiiray:clamp") == 2.0
    assert specs[plain].getattribute("fiiray:biased") is None

"""The physical sky against what single scattering in Earth's atmosphere must give: the
transmittance of the sun through an airmass, a blue zenith, a red low sun, mirror symmetry about
the sun's plane, the ground's one bounce, and the two lights it becomes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from test_scene_loader import check_error, write_scene

from fiiray import _native, load_scene
from fiiray.errors import SceneError

# Sea-level scattering of the primaries' wavelengths and scale heights (Bruneton & Neyret 2008).
RAYLEIGH = np.array([5.8e-6, 13.5e-6, 33.1e-6])
MIE_EXTINCTION = 21e-6 / 0.9


def test_sun_is_dimmed_by_the_zenith_optical_depth_times_the_airmass() -> None:
    # For a high sun the atmosphere is nearly flat: T = exp(-tau / sin(elevation)).
    tau = RAYLEIGH * 8000 + MIE_EXTINCTION * 1200
    for elevation in (90.0, 60.0, 40.0):
        _, sun = _native.sky_map({"sunElevation": elevation, "resolution": 64})
        expected = np.exp(-tau / np.sin(np.radians(elevation)))
        np.testing.assert_allclose(sun, expected, rtol=3e-3)


def test_the_clear_sky_is_blue_and_the_low_sun_red() -> None:
    noon, sun_noon = _native.sky_map({"sunElevation": 60.0, "resolution": 128})
    zenith = noon[0].mean(axis=0)
    assert zenith[2] > zenith[1] > zenith[0] > 0
    _, sun_low = _native.sky_map({"sunElevation": 3.0, "resolution": 128})
    assert sun_low[0] / sun_low[2] > 10 * sun_noon[0] / sun_noon[2]
    # Haze (more dust) whitens the sky: the blue share of the zenith falls.
    hazy, _ = _native.sky_map({"sunElevation": 60.0, "dustDensity": 8.0, "resolution": 128})
    hz = hazy[0].mean(axis=0)
    assert hz[2] / hz.sum() < zenith[2] / zenith.sum()


def test_the_sky_is_symmetric_about_the_sun_and_brightest_toward_it() -> None:
    # Sun at azimuth 0 (+x): column x looks along phi = pi (1 - 2 (x + 1/2) / w), so the
    # mirror image phi -> -phi of column x is column w - 1 - x.
    sky, _ = _native.sky_map({"sunElevation": 20.0, "sunAzimuth": 0.0, "resolution": 256})
    upper = sky[: sky.shape[0] // 2]
    np.testing.assert_allclose(upper, upper[:, ::-1], rtol=1e-4, atol=1e-9)
    near_horizon = upper[-4].sum(axis=1)
    assert abs(np.argmax(near_horizon) - sky.shape[1] // 2) <= 2


def test_the_ground_reflects_its_albedo_of_what_reaches_it() -> None:
    sky, sun = _native.sky_map(
        {"sunElevation": 45.0, "groundAlbedo": (0.2, 0.4, 0.6), "resolution": 128}
    )
    h, w = sky.shape[:2]
    theta = np.pi * (np.arange(h // 2) + 0.5) / h
    solid = (2 * np.pi / w) * (np.pi / h) * np.sin(theta)
    sky_irradiance = np.einsum("ywc,y->c", sky[: h // 2], np.cos(theta) * solid)
    irradiance = sky_irradiance + np.array(sun) * np.sin(np.radians(45.0))
    np.testing.assert_allclose(
        sky[-1, 0], np.array([0.2, 0.4, 0.6]) * irradiance / np.pi, rtol=1e-4
    )
    assert np.all(sky[h // 2 :] == sky[-1, 0])


def test_a_sky_is_an_environment_and_a_sun() -> None:
    b = _native.SceneBuilder()
    b.set_camera("pinhole", {"pos": (0, 0, 1), "lookAt": (1, 0, 1), "up": (0, 0, 1)})
    b.set_environment_sky({"sunElevation": 30.0, "sunAzimuth": 90.0, "resolution": 64})
    info = b.build().info()
    assert info["light_types"] == {"image": 1, "directional": 1}
    # A sun below the horizon leaves the twilight sky alone.
    b.set_environment_sky({"sunElevation": -5.0, "resolution": 64})
    assert b.build().info()["light_types"] == {"image": 1}


def test_the_sun_stands_where_it_is_told() -> None:
    # A camera looking at the sun's direction sees it: the brightest pixel is the centre.
    d = (
        np.cos(np.radians(35)) * np.cos(np.radians(120)),
        np.cos(np.radians(35)) * np.sin(np.radians(120)),
        np.sin(np.radians(35)),
    )
    b = _native.SceneBuilder()
    b.set_camera("pinhole", {"pos": (0, 0, 0), "lookAt": d, "up": (0, 0, 1), "fov": 4})
    b.set_environment_sky(
        {"sunElevation": 35.0, "sunAzimuth": 120.0, "sunSize": 1.0, "resolution": 64}
    )
    settings = {"width": 15, "height": 15, "integrator": "path", "filter": "box"}
    c = _native.render_chunk(b.build(), settings, (0, 0, 15, 15), (0, 16))
    lum = (c["radiance"] / c["weight"][..., None]).sum(axis=2)
    disk = lum > 0.5 * lum.max()
    rows, cols = np.nonzero(disk)
    assert abs(rows.mean() - 7) < 0.5 and abs(cols.mean() - 7) < 0.5
    # A 1-degree disk seen through 4 / 15 degree pixels covers about pi (0.5 / 0.267)^2 of them.
    assert 6 <= disk.sum() <= 18
    assert lum.max() > 100 * lum[0, 0]


SKY = """  <environment type="sky">
    <sunElevation>25</sunElevation><sunAzimuth>-40</sunAzimuth>
    <groundAlbedo r="0.2" g="0.2" b="0.2"/><resolution>64</resolution>
  </environment>"""


def test_sky_in_a_scene_file(tmp_path: Path) -> None:
    scene = load_scene(write_scene(tmp_path, environment=SKY))
    assert scene.info()["light_types"]["directional"] == 1


@pytest.mark.parametrize(
    "text,marker,phrases",
    [
        (
            SKY.replace("sunAzimuth", "sunAzimut"),
            "sunAzimut",
            ["unknown parameter <sunAzimut>", "did you mean <sunAzimuth>"],
        ),
        (
            SKY.replace("<sunElevation>25", "<sunElevation>95"),
            "sunElevation",
            ["<sunElevation> is 95", "<= 90"],
        ),
        (
            SKY.replace("<resolution>64", '<sunDirection x="0" y="0" z="1"/><resolution>64'),
            'type="sky"',
            ["sunDirection or sunElevation/sunAzimuth, not both"],
        ),
        (
            SKY.replace("<resolution>64", "<resolution>63"),
            'type="sky"',
            ["resolution must be an even whole number"],
        ),
    ],
)
def test_bad_skies_are_refused(tmp_path: Path, text: str, marker: str, phrases: list[str]) -> None:
    path = write_scene(tmp_path, environment=text)
    with pytest.raises(SceneError) as error:
        load_scene(path)
    check_error(error.value, path, marker, *phrases)

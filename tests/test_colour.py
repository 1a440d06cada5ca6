"""Display views and looks (fiiray.colour, fiiray.filmic) against values worked out independently:
the sRGB formula, the ACES output transform reached through OpenColorIO's built-in transform
registry with matrices computed here from the primaries, and the filmic view's documented chain
evaluated in numpy; the EXR chromaticities, the LUT the viewer applies, and the CLI's --view."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import PyOpenColorIO as ocio
import pytest
from cli_runner import run_cli

from fiiray import colour, filmic, view_lut
from fiiray.imageio import read_image, tone_map, write_image

REPO = Path(__file__).resolve().parents[1]
CORNELL = REPO / "scenes" / "cornell-box" / "cornell-box.xml"


def srgb(x: np.ndarray) -> np.ndarray:
    """IEC 61966-2-1, written out again here (float64)."""
    x = np.clip(np.asarray(x, np.float64), 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)


def srgb_decode(e: np.ndarray) -> np.ndarray:
    e = np.asarray(e, np.float64)
    return np.where(e <= 0.04045, e / 12.92, ((e + 0.055) / 1.055) ** 2.4)


def rgb_to_xyz(primaries: np.ndarray, white: tuple[float, float]) -> np.ndarray:
    """The RGB -> XYZ matrix of chromaticities (3, 2) and a white point (SMPTE RP 177)."""

    def xyz(x: float, y: float) -> np.ndarray:
        return np.array([x / y, 1.0, (1 - x - y) / y])

    columns = np.stack([xyz(*p) for p in primaries], axis=1)
    return columns * np.linalg.solve(columns, xyz(*white))


REC709 = np.array([[0.64, 0.33], [0.30, 0.60], [0.15, 0.06]])
D65 = (0.3127, 0.3290)
AP0 = np.array([[0.7347, 0.2653], [0.0, 1.0], [0.0001, -0.0770]])
ACES_WHITE = (0.32168, 0.33767)
BRADFORD = np.array(
    [[0.8951, 0.2664, -0.1614], [-0.7502, 1.7135, 0.0367], [0.0389, -0.0685, 1.0296]]
)


def bradford(source: tuple[float, float], target: tuple[float, float]) -> np.ndarray:
    def cone(w: tuple[float, float]) -> np.ndarray:
        x, y = w
        return BRADFORD @ np.array([x / y, 1.0, (1 - x - y) / y])

    return np.linalg.inv(BRADFORD) @ np.diag(cone(target) / cone(source)) @ BRADFORD


COLOURS = np.array(
    [
        [0.18, 0.18, 0.18],
        [0.0, 0.0, 0.0],
        [1.0, 1.0, 1.0],
        [0.5, 0.2, 0.1],
        [0.05, 0.3, 0.6],
        [0.9, 0.0, 0.0],
        [4.0, 2.0, 1.0],
        [0.002, 0.001, 0.0005],
    ]
)


def test_the_standard_view_is_the_srgb_curve_of_the_clamped_values() -> None:
    x = np.concatenate([COLOURS, [[-1.0, 2.0, 0.0031308]]])
    # OpenColorIO's linear segment has the slope that makes the two pieces meet exactly
    # (12.9232), the standard's the rounded 12.92: 2.5e-4 apart in the darkest 1% of codes.
    np.testing.assert_allclose(colour.display(x, "standard"), srgb(x), atol=2e-6, rtol=3e-4)
    assert colour.display(np.array([[0.18] * 3]))[0, 0] == pytest.approx(0.46135, abs=1e-5)


def test_standard_pngs_keep_their_8_bit_values_but_at_float32_rounding_ties() -> None:
    # Every value of a fine ramp and a spread of float32 bit patterns in [0, 1]: OpenColorIO
    # computes in float32, fiiRay's earlier encoder in float64, so a value within float32
    # rounding of a half level may land one level over; measured 1.3e-5 of them.
    ramp = np.linspace(0.0, 1.0, 3 * 2**20, dtype=np.float32)
    patterns = np.arange(0, 0x3F800001, 997, dtype=np.uint32).view(np.float32)
    for x in (ramp, patterns[: len(patterns) // 3 * 3]):
        pixels = x.reshape(-1, 1, 3)
        old = np.round(srgb(pixels) * 255).astype(int)
        new = tone_map(pixels).astype(int)
        assert np.abs(new - old).max() <= 1
        assert np.count_nonzero(new != old) <= 3e-5 * x.size


def test_the_aces_view_is_the_aces_1_0_sdr_video_output_transform() -> None:
    # Rec.709 -> XYZ (D65) -> Bradford to the ACES white -> AP0, from the primaries; then the
    # output transform from OpenColorIO's registry (not the config), XYZ -> Rec.709, sRGB.
    to_ap0 = np.linalg.inv(rgb_to_xyz(AP0, ACES_WHITE)) @ bradford(D65, ACES_WHITE)
    to_ap0 = to_ap0 @ rgb_to_xyz(REC709, D65)
    output = ocio.BuiltinTransform("ACES-OUTPUT - ACES2065-1_to_CIE-XYZ-D65 - SDR-VIDEO_1.0")
    cpu = ocio.Config.CreateRaw().getProcessor(output).getDefaultCPUProcessor()
    xyz = np.ascontiguousarray((COLOURS @ to_ap0.T).astype(np.float32))
    cpu.applyRGB(xyz)
    display = xyz.astype(np.float64) @ np.linalg.inv(rgb_to_xyz(REC709, D65)).T
    np.testing.assert_allclose(colour.display(COLOURS, "aces"), srgb(display), atol=3e-4)
    # Published values (ACES Central, "Understanding the sRGB RRT/ODT"): scene 1.0 shows as
    # 0.812, the inverse of display white is 16.292; mid grey 0.18 lands at about 0.36.
    grey, white, top = colour.display(np.array([[0.18] * 3, [1.0] * 3, [16.292] * 3]), "aces")
    np.testing.assert_allclose(white, 0.812, atol=5e-4)
    np.testing.assert_allclose(top, 1.0, atol=2e-3)
    np.testing.assert_allclose(grey, 0.36, atol=0.005)


def filmic_by_formula(x: np.ndarray) -> np.ndarray:
    """fiiray.filmic's documented chain, step by step, in float64."""
    y = x @ np.array(filmic.REC709_LUMINANCE)
    a = filmic.INSET
    inset = (1 - a) * x + a * y[..., None]
    stops = np.log2(np.maximum(inset, 1e-10) / 0.18)
    t = np.clip((stops + 10.0) / 16.5, 0.0, 1.0)
    display = srgb_decode(filmic.curve(t))
    out = (display - a * (display @ np.array(filmic.REC709_LUMINANCE))[..., None]) / (1 - a)
    return srgb(out)


def test_the_filmic_view_is_its_documented_chain() -> None:
    x = np.concatenate([COLOURS, [[20.0, 20.0, 20.0], [100.0, 1.0, 0.0], [1e-5, 1e-4, 0.0]]])
    np.testing.assert_allclose(colour.display(x, "filmic"), filmic_by_formula(x), atol=2e-4)
    grey, black, white = colour.display(np.array([[0.18] * 3, [0.0] * 3, [16.4] * 3]), "filmic")
    np.testing.assert_allclose(grey, srgb(0.18), atol=1e-4)  # mid grey as in standard
    np.testing.assert_array_equal(black, 0.0)
    np.testing.assert_allclose(white, 1.0, atol=1e-6)  # 2^6.5 x mid grey and above: white


def test_the_filmic_curve_passes_its_pivot_with_the_srgb_slope_and_ends_at_0_and_1() -> None:
    assert filmic.curve(np.array([0.0, 1.0])).tolist() == [0.0, 1.0]
    assert float(filmic.curve(filmic.PIVOT_T)) == pytest.approx(srgb(0.18), abs=1e-12)
    h = 1e-7
    for side in (-1, 1):  # both halves: C1 at the pivot
        slope = (filmic.curve(filmic.PIVOT_T + side * h) - filmic.curve(filmic.PIVOT_T)) / h
        standard = (srgb(0.18 * 2 ** (side * h * 16.5)) - srgb(0.18)) / h
        assert side * slope == pytest.approx(side * standard, rel=1e-4)


def test_the_filmic_view_is_monotone_and_inside_0_1_and_takes_bright_colours_to_white() -> None:
    stops = np.linspace(-16, 12, 2000)
    for direction in ([1, 1, 1], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 0.5, 0.1]):
        x = 0.18 * 2.0 ** stops[:, None] * np.array(direction, np.float64)
        out = colour.display(x, "filmic").astype(np.float64)
        # Brighter is never darker: luminance and the largest channel rise. The undone inset
        # lets a pure primary's other channels dip by under a tenth of an 8-bit level first.
        luminance = srgb_decode(out) @ np.array(filmic.REC709_LUMINANCE)
        assert (np.diff(luminance) >= 0).all(), direction
        assert (np.diff(out[:, int(np.argmax(direction))]) >= 0).all(), direction
        assert np.diff(out, axis=0).min() > -0.1 / 255, direction
    rng = np.random.default_rng(3)
    wild = rng.normal(0, 1, (20000, 3)) * 10.0 ** rng.uniform(-6, 6, (20000, 1))
    wild[:3] = [[np.nan, 1, 1], [np.inf, -np.inf, 0], [1e30, -1e30, 0]]
    out = colour.display(wild, "filmic")
    assert np.isfinite(out).all() and out.min() >= 0.0 and out.max() <= 1.0
    # A per-channel curve would keep a bright pure red pure red; the inset takes it to white.
    assert colour.display(np.array([[2000.0, 0.0, 0.0]]), "filmic").min() > 0.95


@pytest.mark.parametrize("view", list(colour.VIEWS))
def test_exposure_is_a_scale_in_scene_linear_before_the_view(view: str) -> None:
    for stops in (-2.0, 1.5):
        np.testing.assert_allclose(
            colour.display(COLOURS, view, exposure=stops),
            colour.display(COLOURS * 2.0**stops, view),
            atol=1e-6,
        )


def test_looks_change_contrast_about_mid_grey_or_compress_the_gamut() -> None:
    x = np.array([[0.18] * 3, [0.05] * 3, [0.6] * 3])
    for look, power in (("high-contrast", 1.25), ("low-contrast", 0.8)):
        np.testing.assert_allclose(
            colour.display(x, "standard", look), srgb(0.18 * (x / 0.18) ** power), atol=1e-5
        )
    # Gamut compression (in ACEScg, whose gamut holds Rec.709's) leaves greys and colours well
    # inside alone and brings a colour outside ACEScg (a negative channel there) to its edge.
    inside = np.array([[0.18] * 3, [0.3, 0.25, 0.2]])
    np.testing.assert_allclose(
        colour.apply(inside, "standard", "gamut-compress"), colour.apply(inside), atol=1e-5
    )
    config = colour.config()
    compress = config.getProcessor(colour.LOOKS["gamut-compress"].make()).getDefaultCPUProcessor()
    to_acescg = config.getProcessor(
        ocio.ColorSpaceTransform(src=colour.WORKING_SPACE, dst="ACEScg")
    ).getDefaultCPUProcessor()
    outside = np.array([[0.0, 0.5, -0.4], [1.0, -0.2, -0.1]], np.float32)
    before, after = outside.copy(), outside.copy()
    compress.applyRGB(after)
    to_acescg.applyRGB(before)
    to_acescg.applyRGB(after)
    assert before.min() < -0.08 and after.min() > -0.01
    with pytest.raises(ValueError, match="unknown look 'punchy'; use one of: none"):
        colour.display(x, "standard", "punchy")
    with pytest.raises(ValueError, match="unknown view 'agx'; use one of: standard, filmic, aces"):
        colour.display(x, "agx")


def test_the_lut_holds_the_views_values_at_its_lattice_points() -> None:
    lut = view_lut.bake("aces", "none")
    n = lut.size
    nodes = lut.mid_grey * 2.0 ** np.linspace(lut.log2_min, lut.log2_max, n)
    for r, g, b in ((0, 0, 0), (n - 1, 3, 17), (n // 2, n // 2, n // 2), (5, 40, 60)):
        expected = colour.display(np.array([[nodes[r], nodes[g], nodes[b]]]), "aces")[0]
        np.testing.assert_allclose(lut.table[b, g, r], expected, atol=1e-6)
    np.testing.assert_allclose(view_lut.shaper(np.array([0.0, 0.18, 1e9])), [0.0, 14 / 24, 1.0])


def test_exrs_stay_linear_and_name_rec709_primaries_and_d65(tmp_path: Path) -> None:
    rgb = np.array([[[0.5, 2.0, 0.01]]], np.float32)
    path = tmp_path / "a.exr"
    write_image(path, rgb, view="aces", look="high-contrast")  # views are for displays only
    np.testing.assert_array_equal(read_image(path), rgb)
    inp = oiio.ImageInput.open(str(path))
    try:
        chromaticities = inp.spec().getattribute("chromaticities")
    finally:
        inp.close()
    np.testing.assert_allclose(chromaticities, colour.CHROMATICITIES, rtol=1e-6)
    assert chromaticities[-2:] == pytest.approx(D65)


def test_render_writes_the_png_through_the_chosen_view(tmp_path: Path) -> None:
    exr, png = tmp_path / "out.exr", tmp_path / "out.png"
    args = [str(CORNELL), "-o", str(exr), "-o", str(png), "--spp", "2", "--resolution", "16x16"]
    done = run_cli("render", *args, "--view", "filmic", "--look", "low-contrast", "-q")
    assert done.returncode == 0, done.stderr
    linear = read_image(exr)
    expected = tone_map(linear, view="filmic", look="low-contrast")
    np.testing.assert_array_equal(np.round(read_image(png) * 255).astype(np.uint8), expected)
    assert not np.array_equal(expected, tone_map(linear))
    bad = run_cli("render", str(CORNELL), "-o", str(png), "--view", "agx")
    assert bad.returncode == 2
    assert "invalid choice: 'agx' (choose from 'standard', 'filmic', 'aces')" in bad.stderr

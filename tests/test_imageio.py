"""fiiray.imageio: lossless float formats, PNG tone mapping, clear errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest

from fiiray.imageio import encode_image, read_image, tone_map, write_image
from fiiray.srgb import srgb_oetf


def _read_png_bytes(path: Path) -> np.ndarray:
    # Read the stored 8-bit values directly, not through read_image, to test the encoding itself.
    inp = oiio.ImageInput.open(str(path))
    assert inp is not None, oiio.geterror()
    try:
        assert inp.spec().format == oiio.UINT8
        return np.asarray(inp.read_image(oiio.UINT8))
    finally:
        inp.close()


def test_exr_round_trip_is_exact(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    # Cover tiny, huge, zero and negative values: EXR float32 must keep every bit.
    rgb = (rng.standard_normal((7, 5, 3)) * 10.0 ** rng.integers(-20, 20, (7, 5, 3))).astype(
        np.float32
    )
    rgb[0, 0] = (0.0, 1e-30, 3.0e38)
    path = tmp_path / "a.exr"
    write_image(path, rgb)
    back = read_image(path)
    assert back.dtype == np.float32
    assert back.shape == (7, 5, 3)
    np.testing.assert_array_equal(back, rgb)


def test_exr_keeps_row_order(tmp_path: Path) -> None:
    # Row 0 is the top of the image everywhere in fiiRay; a flipped writer would break that.
    rgb = np.zeros((4, 2, 3), np.float32)
    rgb[0, :, 0] = 1.0
    path = tmp_path / "top.exr"
    write_image(path, rgb)
    back = read_image(path)
    assert back[0, 0, 0] == 1.0 and back[3, 0, 0] == 0.0


def test_exr_exposure_scales(tmp_path: Path) -> None:
    rgb = np.full((2, 2, 3), 0.25, np.float32)
    path = tmp_path / "e.exr"
    write_image(path, rgb, exposure=2.0)
    np.testing.assert_array_equal(read_image(path), np.full((2, 2, 3), 1.0, np.float32))


def test_hdr_round_trip_is_close(tmp_path: Path) -> None:
    # Radiance HDR is RGBE: one shared exponent, 8-bit mantissas, so each channel is exact to
    # about 1/128 of the pixel's brightest channel.
    rng = np.random.default_rng(2)
    rgb = rng.uniform(0.01, 100.0, (6, 4, 3)).astype(np.float32)
    path = tmp_path / "a.hdr"
    write_image(path, rgb)
    back = read_image(path)
    assert back.shape == (6, 4, 3)
    tolerance = rgb.max(axis=2, keepdims=True) / 128.0
    assert np.all(np.abs(back - rgb) <= tolerance)


def test_png_tone_mapping_known_values(tmp_path: Path) -> None:
    # Known sRGB encodings (x 255, rounded): 0 -> 0, 1 -> 255, 0.5 -> 0.7354 -> 188,
    # 0.0031308 -> 0.04045 -> 10, 0.18 (mid grey) -> 0.4614 -> 118; above 1 and +inf clamp to
    # 255, negative values and NaN give 0.
    linear = np.array([[0.0, 1.0, 0.5, 0.0031308, 0.18, 4.0, -1.0, np.nan]], np.float32)
    rgb = np.repeat(linear[:, :, None], 3, axis=2)
    path = tmp_path / "t.png"
    write_image(path, rgb)
    stored = _read_png_bytes(path)
    assert stored.shape == (1, 8, 3)
    np.testing.assert_array_equal(stored[0, :, 0], [0, 255, 188, 10, 118, 255, 0, 0])
    # All three channels get the same curve.
    np.testing.assert_array_equal(stored[..., 0], stored[..., 2])


def test_png_exposure_is_in_stops(tmp_path: Path) -> None:
    rgb = np.full((1, 1, 3), 0.125, np.float32)
    path = tmp_path / "x.png"
    write_image(path, rgb, exposure=2.0)  # 0.125 * 4 = 0.5 -> 188
    assert _read_png_bytes(path)[0, 0, 0] == 188
    write_image(path, rgb, exposure=-1.0)  # 0.0625 -> 0.2773 -> 71
    assert _read_png_bytes(path)[0, 0, 0] == 71


def test_png_read_image_gives_display_values(tmp_path: Path) -> None:
    path = tmp_path / "x.png"
    write_image(path, np.full((2, 3, 3), 1.0, np.float32))
    back = read_image(path)
    assert back.shape == (2, 3, 3)
    np.testing.assert_array_equal(back, 1.0)


def test_tone_map_matches_oetf_formula() -> None:
    x = np.linspace(0.0, 1.0, 1001)
    expected = np.round(
        np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055) * 255.0
    ).astype(np.uint8)
    np.testing.assert_array_equal(tone_map(x[:, None])[:, 0], expected)  # one grey channel
    # The curve is continuous at the breakpoint (both pieces give 0.04045 there).
    assert abs(float(srgb_oetf(np.array(0.0031308))) - 0.04045) < 1e-5


def test_extension_is_case_insensitive(tmp_path: Path) -> None:
    path = tmp_path / "UPPER.EXR"
    write_image(path, np.ones((1, 1, 3), np.float32))
    assert read_image(path).shape == (1, 1, 3)


@pytest.mark.parametrize("name", ["out.jpg", "out.tiff", "out", "out.exr.bak"])
def test_unknown_extension_is_a_clear_error(tmp_path: Path, name: str) -> None:
    with pytest.raises(ValueError, match=r"unsupported extension.*\.exr, \.hdr, \.png"):
        write_image(tmp_path / name, np.zeros((1, 1, 3), np.float32))
    assert not (tmp_path / name).exists()


def test_bad_shape_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="shape"):
        write_image(tmp_path / "a.exr", np.zeros((2, 2, 5), np.float32))
    with pytest.raises(ValueError, match="shape"):
        write_image(tmp_path / "a.exr", np.zeros(3, np.float32))


def test_unwritable_path_raises_oserror(tmp_path: Path) -> None:
    with pytest.raises(OSError, match="cannot write image"):
        write_image(tmp_path / "missing-dir" / "a.exr", np.zeros((1, 1, 3), np.float32))


def test_read_missing_file(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="no such file"):
        read_image(tmp_path / "nope.exr")


def test_gamma_replaces_the_srgb_curve_and_encode_gives_file_bytes():
    rgb = np.full((4, 4, 3), 0.2, np.float32)
    assert tone_map(rgb, 0.0, gamma=1.0).mean() == pytest.approx(0.2 * 255, abs=1)
    assert tone_map(rgb, 0.0, gamma=2.2).mean() == pytest.approx(255 * 0.2 ** (1 / 2.2), abs=1)
    assert tone_map(rgb, -2.0).mean() < tone_map(rgb).mean() < tone_map(rgb, 2.0).mean()
    assert encode_image(rgb, ".png")[:8] == b"\x89PNG\r\n\x1a\n"

"""Multi-layer EXR output: AOVs under the names Blender and Nuke read (Albedo.R, Normal.X,
Depth.Z, ...), read back with OpenImageIO, from the Python API and from `fiiray render`."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from analytic_scenes import facing_plane
from cli_runner import run_cli

import fiiray
from fiiray.imageio import ImageLayer, read_channels, read_image, write_image
from fiiray.render_output import raw_path

REPO = Path(__file__).resolve().parents[1]
CORNELL = REPO / "scenes" / "cornell-box" / "cornell-box.xml"
COLOUR = (0.2, 0.5, 0.8)
DISTANCE = 3.0


def test_exr_layers_hold_the_aovs_of_a_facing_plane(tmp_path: Path) -> None:
    settings = fiiray.RenderSettings(width=12, height=8, spp=4, aovs=("albedo", "normal", "depth"))
    buffers = fiiray.render_chunk(facing_plane(COLOUR, DISTANCE), settings, seed=1)
    out = tmp_path / "plane.exr"
    assert fiiray.write_render(out, buffers) == [out]
    channels = read_channels(out)
    expected = ["R", "G", "B", "Albedo.R", "Albedo.G", "Albedo.B"]
    expected += ["Normal.X", "Normal.Y", "Normal.Z", "Depth.Z"]
    assert sorted(channels) == sorted(expected)
    for channel, value in zip("RGB", COLOUR, strict=True):
        np.testing.assert_allclose(channels[f"Albedo.{channel}"], value, rtol=1e-5)
    for axis, value in zip("XYZ", (0, 0, 1), strict=True):
        np.testing.assert_allclose(channels[f"Normal.{axis}"], value, atol=1e-6)
    np.testing.assert_allclose(channels["Depth.Z"], DISTANCE, rtol=1e-5)
    beauty = np.stack([channels[c] for c in "RGB"], axis=-1)
    np.testing.assert_allclose(beauty, buffers.image(), rtol=1e-6)


def test_layers_need_an_exr_and_matching_shapes(tmp_path: Path) -> None:
    image = np.zeros((4, 4, 3), np.float32)
    layer = ImageLayer("Depth", ("Z",), np.zeros((4, 4, 1), np.float32))
    with pytest.raises(ValueError, match="only .exr files hold layers"):
        write_image(tmp_path / "a.png", image, layers=[layer])
    with pytest.raises(ValueError, match="layer Depth has shape"):
        write_image(tmp_path / "a.exr", image, layers=[ImageLayer("Depth", ("Z",), image)])
    with pytest.raises(ValueError, match="channel names repeat"):
        write_image(tmp_path / "a.exr", image, layers=[layer, layer])


def test_cli_writes_the_requested_aovs_as_layers(tmp_path: Path) -> None:
    exr, png = tmp_path / "cornell.exr", tmp_path / "cornell.png"
    common = ["--resolution", "16x12", "--spp", "2", "--seed", "3"]
    aovs = "albedo,depth,object_id,material_id"
    proc = run_cli("render", str(CORNELL), "-o", str(exr), "-o", str(png), *common, "--aov", aovs)
    assert proc.returncode == 0, proc.stderr
    channels = read_channels(exr)
    assert sorted(channels) == sorted(
        ["R", "G", "B", "Albedo.R", "Albedo.G", "Albedo.B", "Depth.Z", "IndexOB.X", "IndexMA.X"]
    )
    # The box's objects and materials (from 1; 0 beside the box), whole numbers in the file too.
    for channel in ("IndexOB.X", "IndexMA.X"):
        ids = channels[channel]
        assert np.array_equal(ids, np.rint(ids)) and len(np.unique(ids)) >= 3
    # The same render through the API: the layers are its AOVs, and the PNG holds the beauty.
    scene = fiiray.load_scene(CORNELL)
    settings = scene.settings.replace(width=16, height=12, spp=2, seed=3, aovs=("albedo", "depth"))
    buffers = fiiray.render_chunk(scene, settings)
    albedo = np.stack([channels[f"Albedo.{c}"] for c in "RGB"], axis=-1)
    np.testing.assert_allclose(albedo, buffers.aov_image("albedo"), rtol=1e-6)
    np.testing.assert_allclose(channels["Depth.Z"], buffers.aov_image("depth")[..., 0], rtol=1e-6)
    assert 0.1 < float(albedo.mean()) < 1 and float(channels["Depth.Z"].max()) > 0
    assert read_image(png).shape == (12, 16, 3)


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (["--aov", "albedo,nromal", "-o", "x.exr"], ["unknown AOV 'nromal'", "albedo, normal"]),
        (["--aov", "albedo", "-o", "x.png"], ["--aov needs an .exr output"]),
        (
            ["--aov", "albedo", "--integrator", "pssmlt", "-o", "x.exr"],
            ["pssmlt", "path, simple, light or bidir"],
        ),
    ],
)
def test_bad_aov_requests_are_one_line_usage_errors(
    tmp_path: Path, args: list[str], fragments: list[str]
) -> None:
    args = [str(tmp_path / a) if a.startswith("x.") else a for a in args]
    proc = run_cli("render", str(CORNELL), "--spp", "1", "--resolution", "8x8", *args)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    line = proc.stderr.strip().splitlines()[-1]
    assert line.startswith("fiiray: error:")
    for fragment in fragments:
        assert fragment in line, line
    assert not any(tmp_path.iterdir()), "nothing is written for a bad request"


def test_raw_path_sits_beside_the_output() -> None:
    assert raw_path(Path("out/frame.png")) == Path("out/frame.raw.png")

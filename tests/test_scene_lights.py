"""The scene format's lights: <lights> lamps and image environments, loaded through the loader
and the native builder, and every bad value refused with file, line, element and fix."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest
from test_scene_loader import check_error, write_scene

from fiiray import load_scene
from fiiray.errors import SceneError
from fiiray.scene_loader import parse_scene
from fiiray.submit import bundle_scene

LIGHTS = """  <lights>
    <light type="point"><position x="1" y="-2" z="3"/><intensity r="40" g="38" b="30"/></light>
    <light type="spot" name="key">
      <position x="0" y="0" z="3"/><target x="0" y="0" z="0"/>
      <intensity r="100" g="100" b="100"/><cutoffAngle>30</cutoffAngle><blend>0.15</blend>
    </light>
    <light type="directional"><direction x="-0.3" y="0.5" z="-1"/><angle>0.53</angle></light>
  </lights>"""


def write_image(path: Path, pixels: np.ndarray, fmt: str = "float") -> None:
    h, w, c = pixels.shape
    out = oiio.ImageOutput.create(str(path))
    assert out is not None, oiio.geterror()
    out.open(str(path), oiio.ImageSpec(w, h, c, fmt))
    out.write_image(pixels)
    out.close()


def sky(h: int = 8) -> np.ndarray:
    img = np.full((h, 2 * h, 3), 0.5, np.float32)
    img[0] = (4.0, 3.0, 2.0)
    return img


def lamp(kind: str, body: str = "") -> str:
    """A <lights> holding one lamp at the origin of type `kind` with `body` as its children."""
    return f'<lights><light type="{kind}"><position x="0" y="0" z="0"/>{body}</light></lights>'


def environment(path: str = "sky.exr", extra: str = "", children: str = "") -> str:
    return f'  <environment type="image" path="{path}" {extra}>{children}</environment>'


def test_lamps_load_with_their_parameters(tmp_path: Path) -> None:
    path = write_scene(tmp_path, lights=LIGHTS)
    d = parse_scene(path)
    assert [light.type for light in d.lights] == ["point", "spot", "directional"]
    assert d.lights[0].params == {"position": (1.0, -2.0, 3.0), "intensity": (40.0, 38.0, 30.0)}
    assert d.lights[1].params["blend"] == 0.15 and d.lights[1].params["target"] == (0, 0, 0)
    info = load_scene(path).info()
    lamps = {"area": 1, "point": 1, "spot": 1, "directional": 1, "constant": 1}
    assert info["light_types"] == lamps
    assert info["lights"] == 5


def test_a_spot_projects_a_texture_from_the_scene_file(tmp_path: Path) -> None:
    tmp_path.mkdir(exist_ok=True)
    write_image(tmp_path / "slide.exr", sky())
    textures = '  <textures><texture type="image" name="slide" path="slide.exr"/></textures>'
    spot = lamp("spot", '<pattern texture="slide"/><up x="0" y="1" z="0"/>')
    path = write_scene(tmp_path, lights=f"  {spot}", textures=textures)
    assert parse_scene(path).lights[0].params["up"] == (0.0, 1.0, 0.0)
    info = load_scene(path).info()
    assert info["textures"] == 1 and info["texture_bytes"] > 0
    # A pattern names a texture; a spot's up must leave the axis.
    unknown = lamp("spot", '<pattern texture="nope"/>')
    bad = write_scene(tmp_path / "bad", lights=f"  {unknown}")
    with pytest.raises(SceneError) as error:
        load_scene(bad)
    check_error(error.value, bad, "<pattern", "texture 'nope' is not defined")
    along_axis = lamp("spot", '<up x="0" y="0" z="1"/>')
    bad = write_scene(tmp_path / "up", lights=f"  {along_axis}")
    with pytest.raises(SceneError) as error:
        load_scene(bad)
    check_error(error.value, bad, 'type="spot"', "'up' must not be parallel to the axis")


def test_a_scene_lit_only_by_lamps_is_not_dark(tmp_path: Path) -> None:
    objects = """  <objects><obj name="floor"><prim name="tri" type="mesh"/></obj></objects>"""
    path = write_scene(tmp_path, lights=LIGHTS, objects=objects, environment=None)
    assert not any("no light" in w for w in parse_scene(path).warnings)
    path = write_scene(tmp_path / "dark", objects=objects, environment=None)
    assert any("no light" in w for w in parse_scene(path).warnings)


def test_image_environment_loads_rotated_and_scaled(tmp_path: Path) -> None:
    write_image(tmp_path / "sky.exr", sky())
    children = '<rotate axis="z" angle="90"/><rotate axis="x" angle="10"/>'
    path = write_scene(tmp_path, environment=environment(extra='scale="2"', children=children))
    d = parse_scene(path)
    image = d.environment_image
    assert image is not None and image.scale == 2.0
    np.testing.assert_allclose(image.texels, sky(), rtol=1e-6)
    c, s = np.cos(np.radians(10)), np.sin(np.radians(10))
    expected = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]]) @ np.array(
        [[1, 0, 0], [0, c, -s], [0, s, c]]
    )
    np.testing.assert_allclose(image.rotation, expected, atol=1e-12)
    assert str(tmp_path / "sky.exr") in d.files
    info = load_scene(path).info()
    assert info["light_types"]["image"] == 1 and "environment" in info["features"]


def test_eight_bit_maps_are_decoded_from_srgb(tmp_path: Path) -> None:
    texels = np.full((4, 8, 3), 128, np.uint8)
    write_image(tmp_path / "sky.png", texels, "uint8")
    d = parse_scene(write_scene(tmp_path, environment=environment("sky.png")))
    assert d.environment_image is not None
    np.testing.assert_allclose(
        d.environment_image.texels, ((128 / 255 + 0.055) / 1.055) ** 2.4, rtol=1e-5
    )


def test_a_bundle_carries_the_environment_map(tmp_path: Path) -> None:
    import io
    import zipfile

    (tmp_path / "maps").mkdir()
    write_image(tmp_path / "maps" / "sky.exr", sky())
    path = write_scene(tmp_path, environment=environment("maps/sky.exr"))
    _, data = bundle_scene(path)
    assert "maps/sky.exr" in zipfile.ZipFile(io.BytesIO(data)).namelist()


@pytest.mark.parametrize(
    "lights,marker,phrases",
    [
        (
            '<lights><light type="pont"/></lights>',
            "pont",
            ["unknown light type 'pont'", "did you mean 'point'"],
        ),
        (
            "<lights><light/></lights>",
            "<light/>",
            ["the light has no type", "point, spot, directional"],
        ),
        (
            '<lights><light type="point"><intensity r="1" g="1" b="1"/></light></lights>',
            'type="point"',
            ["a point light needs <position", "add it"],
        ),
        (
            lamp("point", '<intensty r="1" g="1" b="1"/>'),
            "<intensty",
            ["unknown parameter <intensty>", "did you mean <intensity>"],
        ),
        (
            lamp("point", "<angle>3</angle>"),
            "<angle>3",
            ["<angle> is not a parameter of a point light", "directional"],
        ),
        (
            lamp("point", '<intensity r="-1" g="1" b="1"/>'),
            "<intensity",
            ["r is -1", ">= 0"],
        ),
        (
            '<lights><light type="point"><position x="nan" y="0" z="0"/></light></lights>',
            "<position",
            ["x is nan", "finite"],
        ),
        (
            lamp("spot", "<beamWidth>5</beamWidth><blend>0.2</blend>"),
            'type="spot"',
            ["the spot light was refused", "exclude each other"],
        ),
        (
            '<lights><light type="directional"><direction x="0" y="0" z="0"/></light></lights>',
            'type="directional"',
            ["direction is zero"],
        ),
    ],
)
def test_bad_lights_are_refused(
    tmp_path: Path, lights: str, marker: str, phrases: list[str]
) -> None:
    path = write_scene(tmp_path, lights=f"  {lights}")
    with pytest.raises(SceneError) as error:
        load_scene(path)
    check_error(error.value, path, marker, *phrases)


def test_bad_environment_maps_are_refused(tmp_path: Path) -> None:
    folder = tmp_path / "scene"
    folder.mkdir()
    write_image(folder / "square.exr", np.ones((8, 8, 3), np.float32))
    write_image(folder / "black.exr", np.zeros((8, 16, 3), np.float32))
    write_image(folder / "nan.exr", np.full((8, 16, 3), np.nan, np.float32))
    (folder / "corrupt.exr").write_bytes(b"\x76\x2f\x31\x01" + b"\x00" * 64)
    (folder / "text.hdr").write_text("not an image")
    write_image(folder / "sky.exr", sky())
    write_image(tmp_path / "outside.exr", sky())
    cases = [
        (environment("missing.exr"), "missing.exr", ["environment map 'missing.exr' not found"]),
        (environment("../outside.exr"), "outside.exr", ["leads outside the scene's folder"]),
        (environment("/abs/sky.exr"), "abs", ["is an absolute path"]),
        (environment("square.exr"), "square.exr", ["8 x 8 texels", "twice as wide"]),
        (environment("black.exr"), "black.exr", ["black everywhere", 'type="black"']),
        (environment("nan.exr"), "nan.exr", ["NaN"]),
        (environment("corrupt.exr"), "corrupt.exr", ["cannot read"]),
        (environment("text.hdr"), "text.hdr", ["cannot read 'text.hdr' as an image"]),
        (environment(extra='scale="-1"'), "sky.exr", ["scale is -1", "> 0"]),
        (environment(extra='scale="inf"'), "sky.exr", ["scale is inf", "finite"]),
        (environment(extra='gain="2"'), "sky.exr", ["unknown attribute 'gain'"]),
        (
            environment(children='<matrix values="2 0 0 0 0 2 0 0 0 0 2 0 0 0 0 1"/>'),
            "<matrix",
            ["must be a rotation"],
        ),
        ('  <environment type="skye"/>', "skye", ["unknown environment type 'skye'", "'sky'"]),
    ]
    for text, marker, phrases in cases:
        path = write_scene(folder, environment=text)
        with pytest.raises(SceneError) as error:
            load_scene(path)
        check_error(error.value, path, marker, *phrases)


def test_a_corrupt_header_with_bytes_that_are_not_text_is_refused(tmp_path: Path) -> None:
    # Found by fuzzing: OpenImageIO's message quotes the header's bytes, which need not be
    # UTF-8 (here a channel list's type name), and reading the message raised UnicodeDecodeError.
    write_image(tmp_path / "sky.exr", sky())
    data = (tmp_path / "sky.exr").read_bytes()
    assert b"chlist\x00" in data
    (tmp_path / "sky.exr").write_bytes(data.replace(b"chlist\x00", b"chlist\xb4\x99\xbd\x00", 1))
    scene = write_scene(tmp_path, environment=environment("sky.exr"))
    with pytest.raises(SceneError) as error:
        load_scene(scene)
    check_error(error.value, scene, "sky.exr", "cannot read 'sky.exr' as an image")


def test_huge_images_are_refused_before_their_pixels_are_read(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # A Radiance header claiming 40000 x 20000 texels and no pixels.
    (tmp_path / "huge.hdr").write_bytes(
        b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 20000 +X 40000\n"
    )
    scene = write_scene(tmp_path, environment=environment("huge.hdr"))
    with pytest.raises(SceneError) as error:
        load_scene(scene)
    check_error(error.value, scene, "huge.hdr", "cannot read 'huge.hdr' as an image")
    # A real image over the texel limit (lowered here to keep the test small).
    monkeypatch.setattr("fiiray.image_input.MAX_TEXELS", 100)
    write_image(tmp_path / "sky.exr", sky())
    scene = write_scene(tmp_path, environment=environment("sky.exr"))
    with pytest.raises(SceneError) as error:
        load_scene(scene)
    check_error(
        error.value, scene, "sky.exr", "16 x 8 texels", "at most 100 texels", "scale it down"
    )

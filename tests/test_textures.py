"""Textures: image lookups (orientation, colour spaces, wraps, MIP levels, memory), the
procedural types, textured material parameters, and <textures> in scene files."""

from __future__ import annotations

import io
import zipfile
from pathlib import Path

import numpy as np
import plyfile
import pytest
from test_scene_lights import write_image
from test_scene_loader import check_error, write_scene

from fiiray import _native, load_scene, render
from fiiray.cli import format_info
from fiiray.errors import SceneError
from fiiray.meshio import MeshData, read_ply, write_bmsh, write_ply
from fiiray.srgb import srgb_eotf
from fiiray.submit import bundle_scene

# An asymmetric 2 x 2 image, row 0 at the top: red, green / blue, white.
CORNERS = np.array([[[255, 0, 0], [0, 255, 0]], [[0, 0, 255], [255, 255, 255]]], dtype=np.uint8)


def lookup(texture: object, uv: list[tuple[float, float]], width: float = 0.0) -> np.ndarray:
    return texture.eval(np.array(uv, np.float32), width)  # type: ignore[attr-defined]


def test_uv_origin_is_the_bottom_left_corner() -> None:
    t = _native.make_texture("image", {"filter": "nearest"}, CORNERS)
    got = lookup(t, [(0.25, 0.75), (0.75, 0.75), (0.25, 0.25), (0.75, 0.25)])
    np.testing.assert_array_equal(got, [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]])


def test_8_bit_texels_are_decoded_from_srgb_unless_linear() -> None:
    grey = np.full((1, 1, 1), 128, np.uint8)
    srgb = lookup(_native.make_texture("image", {}, grey), [(0.5, 0.5)])
    linear = lookup(_native.make_texture("image", {}, grey, linear=True), [(0.5, 0.5)])
    assert srgb[0, 0] == pytest.approx(float(srgb_eotf(np.float32(128 / 255))), rel=1e-5)
    assert linear[0, 0] == pytest.approx(128 / 255, rel=1e-6)


@pytest.mark.parametrize(
    ("wrap", "expected"),
    [("repeat", [1, 0, 0]), ("clamp", [0, 1, 0]), ("mirror", [0, 1, 0])],
)
def test_wrap_modes(wrap: str, expected: list[float]) -> None:
    t = _native.make_texture("image", {"filter": "nearest", "wrap": wrap}, CORNERS)
    # u = 1.25 lies a quarter image past the right edge, in the top half.
    np.testing.assert_array_equal(lookup(t, [(1.25, 0.75)])[0], expected)


def test_channels_and_alpha() -> None:
    rgba = np.zeros((1, 1, 4), np.float32)
    rgba[0, 0] = (0.1, 0.2, 0.3, 0.6)
    for channel, value in [("r", 0.1), ("g", 0.2), ("b", 0.3), ("a", 0.6)]:
        t = _native.make_texture("image", {"channel": channel}, rgba)
        np.testing.assert_allclose(lookup(t, [(0.5, 0.5)])[0], [value] * 3, rtol=1e-6)
    opaque = _native.make_texture("image", {"channel": "a"}, CORNERS)
    np.testing.assert_array_equal(lookup(opaque, [(0.5, 0.5)])[0], [1, 1, 1])


def test_mip_level_follows_the_footprint() -> None:
    rng = np.random.default_rng(3)
    img = rng.random((16, 16, 1), dtype=np.float32)
    t = _native.make_texture("image", {}, img)
    level1 = img[:, :, 0].reshape(8, 2, 8, 2).mean(axis=(1, 3))
    level2 = img[:, :, 0].reshape(4, 4, 4, 4).mean(axis=(1, 3))
    # Texel centres of level 1 (8 x 8); a footprint two level-0 texels wide selects level 1.
    uv = [((x + 0.5) / 8, 1 - (y + 0.5) / 8) for y in range(8) for x in range(8)]
    np.testing.assert_allclose(lookup(t, uv, 2 / 16)[:, 0], level1.ravel(), rtol=1e-5)
    # Half way between levels 1 and 2 in log2 of the width: the mean of the two.
    uv2 = [((x + 0.5) / 4, 1 - (y + 0.5) / 4) for y in range(4) for x in range(4)]
    mid = lookup(t, uv2, 2**1.5 / 16)[:, 0]
    l1_at_l2_centres = level1.reshape(4, 2, 4, 2).mean(axis=(1, 3))  # bilinear at the centre
    np.testing.assert_allclose(mid, 0.5 * (l1_at_l2_centres + level2).ravel(), rtol=1e-5)
    # A footprint wider than the image: the image's mean.
    assert lookup(t, [(0.3, 0.6)], 4.0)[0, 0] == pytest.approx(img.mean(), rel=1e-5)


def test_8_bit_texels_cost_their_bytes_plus_a_third_for_the_pyramid() -> None:
    img = np.zeros((256, 256, 3), np.uint8)
    t = _native.make_texture("image", {}, img)
    per_texel = t.memory_bytes / (256 * 256)
    assert 3 * 4 / 3 <= per_texel < 3 * 4 / 3 * 1.01
    floats = _native.make_texture("image", {}, img.astype(np.float32))
    assert floats.memory_bytes / (256 * 256) < 12 * 4 / 3 * 1.01


def test_checkerboard_matches_mitsuba_and_filters_to_the_mean() -> None:
    t = _native.make_texture("checkerboard", {"color0": (1, 1, 1), "color1": (0, 0, 0)})
    got = lookup(t, [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)])
    np.testing.assert_array_equal(got[:, 0], [1, 0, 0, 1])
    wide = lookup(t, [(0.1, 0.2), (3.3, 7.9)], 40.0)
    np.testing.assert_allclose(wide[:, 0], 0.5, atol=0.02)


def test_scale_multiplies_and_bounds_its_product() -> None:
    base = _native.make_texture("image", {}, np.full((1, 1, 3), 0.5, np.float32))
    t = _native.make_texture("scale", {"texture": base, "scale": (2, 1, 0.5)})
    np.testing.assert_allclose(lookup(t, [(0.5, 0.5)])[0], [1, 0.5, 0.25])
    assert t.max_value == pytest.approx((1, 0.5, 0.25))


def test_projected_mappings() -> None:
    t = _native.make_texture("image", {"filter": "nearest", "mapping": "spherical"}, CORNERS)
    points = np.array([[0, -1, 0.5], [0, 1, -0.5]], np.float32)  # u = 0.25 and 0.75
    got = t.eval(np.zeros((2, 2), np.float32), 0.0, points)
    np.testing.assert_array_equal(got, [[1, 0, 0], [1, 1, 1]])
    planar = _native.make_texture(
        "image", {"filter": "nearest", "mapping": "planar", "scaleU": 0.5}, CORNERS
    )
    got = planar.eval(np.zeros((1, 2), np.float32), 0.0, np.array([[1.5, 0.2, 9]], np.float32))
    np.testing.assert_array_equal(got, [[1, 1, 1]])  # (u, v) = (0.75, 0.2): bottom right


def test_reflectance_textures_must_stay_within_the_parameter_range() -> None:
    bright = _native.make_texture("image", {}, np.full((2, 2, 3), 1.5, np.float32))
    with pytest.raises(ValueError, match="'color'.*\\[1.5, 1.5\\].*\\[0, 1\\]"):
        _native.make_bsdf("diffuse", {"color": bright})
    with pytest.raises(ValueError, match="'ior' cannot be a texture"):
        _native.make_bsdf("glass", {"ior": bright})


def test_textured_diffuse_reflects_the_texel_under_the_hit() -> None:
    row = np.array([[[0, 0, 255], [255, 0, 0]]], np.uint8)  # blue | red
    t = _native.make_texture("image", {"filter": "nearest"}, row)
    bsdf = _native.make_bsdf("diffuse", {"color": t})
    wo = np.array([0, 0, 1], np.float32)
    wi = np.array([[0, 0, 1]], np.float32)
    # The BSDF hook evaluates at uv (0, 0): the left texel.
    np.testing.assert_allclose(bsdf.eval(wo, wi)[0], np.array([0, 0, 1]) / np.pi, rtol=1e-6)


# --------------------------------------------------------------------------- scene files

QUAD_UV = MeshData(
    [[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]],
    [[0, 1, 2], [0, 2, 3]],
    uvs=[[0, 0], [1, 0], [1, 1], [0, 1]],
    name="card",
)

CARD_PARTS = {
    "geometry": '  <mesh name="card" path="card.bmsh"/>',
    "settings": """  <renderSettings><imageWidth>32</imageWidth><imageHeight>32</imageHeight>
    <spp>16</spp><integrator>path</integrator><threads>2</threads></renderSettings>""",
    "environment": '  <environment type="constant"><color r="1" g="1" b="1"/></environment>',
    "camera": """  <camera><type>orthographic</type><pos x="0" y="-5" z="0"/>
    <lookAt x="0" y="0" z="0"/><up x="0" y="0" z="1"/><scale>1</scale></camera>""",
    "objects": '  <objects><obj name="o"><prim name="card" type="mesh" material="card"/></obj>'
    "</objects>",
}


def card_scene(folder: Path, textures: str, material: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    write_bmsh(folder / "card.bmsh", QUAD_UV)
    write_image(folder / "corners.png", CORNERS, "uint8")
    return write_scene(
        folder,
        **CARD_PARTS,
        textures=f"  <textures>{textures}</textures>",
        materials=f"  <materials>{material}</materials>",
    )


def test_a_textured_card_renders_the_image_upright(tmp_path: Path) -> None:
    path = card_scene(
        tmp_path,
        '<texture type="image" name="corners" path="corners.png"><filter>nearest</filter>'
        "</texture>",
        '<mat type="diffuse" name="card"><color texture="corners"/></mat>',
    )
    scene = load_scene(path)
    info = scene.info()
    assert info["textures"] == 1 and "textures" in info["features"]
    assert info["texture_bytes"] >= 12
    assert "textures:    1 (" in format_info(info)
    names = zipfile.ZipFile(io.BytesIO(bundle_scene(path)[1])).namelist()
    assert "corners.png" in names  # farm uploads carry the scene's textures
    img = render(scene)
    # Quadrant means away from the edges the pixel filter blurs: under a white environment a
    # diffuse card shows its albedo.
    quads = img.reshape(2, 16, 2, 16, 3)[:, 3:13, :, 3:13].mean(axis=(1, 3))
    np.testing.assert_allclose(quads[0, 0], [1, 0, 0], atol=0.02)
    np.testing.assert_allclose(quads[0, 1], [0, 1, 0], atol=0.02)
    np.testing.assert_allclose(quads[1, 0], [0, 0, 1], atol=0.02)
    np.testing.assert_allclose(quads[1, 1], [1, 1, 1], atol=0.02)


def test_texture_errors_name_the_element_and_the_fix(tmp_path: Path) -> None:
    cases = [
        (
            '<texture type="image" name="corners" path="corners.png"/>',
            '<mat type="diffuse" name="card"><color texture="coners"/></mat>',
            'texture="coners"',
            ["texture 'coners' is not defined", "did you mean 'corners'"],
        ),
        (
            '<texture type="image" name="corners" path="corners.png"/>',
            '<mat type="glass" name="card"><ior texture="corners"/></mat>',
            '<ior texture="corners"/>',
            ["<ior> cannot be given by a texture"],
        ),
        (
            '<texture type="image" name="corners" path="../corners.png"/>',
            '<mat type="diffuse" name="card"/>',
            '<texture type="image"',
            ["leads outside the scene's folder"],
        ),
        (
            '<texture type="imag" name="corners" path="corners.png"/>',
            '<mat type="diffuse" name="card"/>',
            '<texture type="imag"',
            ["unknown texture type 'imag'", "did you mean 'image'"],
        ),
        (
            '<texture type="image" name="corners" path="corners.png"><wrap>tile</wrap></texture>',
            '<mat type="diffuse" name="card"/>',
            "<wrap>tile",
            ["'tile'", "repeat", "mirror"],
        ),
        (
            '<texture type="checkerboard" name="c"><filter>nearest</filter></texture>',
            '<mat type="diffuse" name="card"/>',
            "<filter>nearest",
            ["not a parameter of a checkerboard texture", "image"],
        ),
    ]
    for i, (textures, material, marker, phrases) in enumerate(cases):
        folder = tmp_path / f"case{i}"
        path = card_scene(folder, textures, material)
        with pytest.raises(SceneError) as error:
            load_scene(path)
        check_error(error.value, path, marker, *phrases)


def test_corrupt_and_oversized_texture_files_are_refused(tmp_path: Path) -> None:
    path = card_scene(
        tmp_path,
        '<texture type="image" name="t" path="bad.png"/>',
        '<mat type="diffuse" name="card"><color texture="t"/></mat>',
    )
    (tmp_path / "bad.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"\0" * 40)
    with pytest.raises(SceneError) as error:
        load_scene(path)
    check_error(error.value, path, "<texture", "bad.png")


FLOOR = MeshData(
    [[-100, -100, 0], [100, -100, 0], [100, 100, 0], [-100, 100, 0]],
    [[0, 1, 2], [0, 2, 3]],
    uvs=[[0, 0], [1, 0], [1, 1], [0, 1]],
    name="floor",
)


def horizon_scene(folder: Path, filter_name: str) -> Path:
    """A checkered floor receding to the horizon under a white sky: each pixel shows the
    mean albedo of the squares under it."""
    folder.mkdir(parents=True, exist_ok=True)
    write_bmsh(folder / "floor.bmsh", FLOOR)
    squares = (np.indices((64, 64)).sum(axis=0) // 8 % 2 * 255).astype(np.uint8)
    write_image(folder / "checks.png", squares[..., None], "uint8")
    return write_scene(
        folder,
        geometry='  <mesh name="floor" path="floor.bmsh"/>',
        settings="""  <renderSettings><imageWidth>48</imageWidth><imageHeight>32</imageHeight>
    <spp>4</spp><integrator>path</integrator><maxDepth>2</maxDepth><threads>2</threads>
    </renderSettings>""",
        environment='  <environment type="constant"><color r="1" g="1" b="1"/></environment>',
        camera="""  <camera><pos x="0" y="-90" z="1"/><lookAt x="0" y="0" z="0.6"/>
    <up x="0" y="0" z="1"/><angle>30</angle></camera>""",
        textures=f"""  <textures><texture type="image" name="checks" path="checks.png">
    <filter>{filter_name}</filter><scaleU>200</scaleU><scaleV>200</scaleV></texture></textures>""",
        materials='  <materials><mat type="diffuse" name="f"><color texture="checks"/></mat>'
        "</materials>",
        objects='  <objects><obj name="o"><prim name="floor" type="mesh" material="f"/></obj>'
        "</objects>",
    )


def test_a_checkerboard_receding_to_the_horizon_converges_without_aliasing(
    tmp_path: Path,
) -> None:
    spread = {}
    for filter_name in ("trilinear", "nearest"):
        scene = load_scene(horizon_scene(tmp_path / filter_name, filter_name))
        frames = np.stack([render(scene, seed=seed)[..., 0] for seed in range(6)])
        # The far floor: the rows just below the horizon, where a pixel covers many squares.
        far = frames[:, 17:24]
        if filter_name == "trilinear":
            assert far.mean() == pytest.approx(0.5, abs=0.03)
        spread[filter_name] = far.var(axis=0).mean()
    assert spread["trilinear"] < 0.1 * spread["nearest"], spread


# --------------------------------------------------------------------------- normal and bump maps


def lit_card(folder: Path, material: str, light_from: tuple[float, float, float]) -> np.ndarray:
    """The card (facing -y, u along +x, v along +z) lit by a unit directional light arriving
    from `light_from`, in a black world: each pixel is rho cos(n', l) / pi."""
    folder.mkdir(parents=True, exist_ok=True)
    ramp = np.tile(np.linspace(0, 1, 64, dtype=np.float32), (4, 1))[..., None]
    write_image(folder / "ramp.exr", ramp)
    travel = ", ".join(f'{axis}="{-v}"' for axis, v in zip("xyz", light_from, strict=True))
    path = card_scene(
        folder,
        '<texture type="image" name="ramp" path="ramp.exr"><filter>bilinear</filter>'
        "<wrap>clamp</wrap></texture>",
        f'<mat type="diffuse" name="white"><color r="1" g="1" b="1"/></mat>{material}',
    )
    text = path.read_text().replace(
        '<environment type="constant"><color r="1" g="1" b="1"/></environment>',
        f'<lights><light type="directional"><direction {travel.replace(", ", " ")}/>'
        "</light></lights>",
    )
    path.write_text(text)
    return render(load_scene(path))[..., 0]


def test_a_normal_map_turns_the_shading_normal(tmp_path: Path) -> None:
    tilt = np.radians(30)
    # The map's normal leans 30 degrees toward +u (world +x); the light arrives 60 degrees
    # from the card's normal on that side, so it meets the mapped normal at 30 degrees.
    colour = (0.5 + 0.5 * np.sin(tilt), 0.5, 0.5 + 0.5 * np.cos(tilt))
    normals = f'<normals r="{colour[0]}" g="{colour[1]}" b="{colour[2]}"/>'
    light = (np.sin(np.radians(60)), -np.cos(np.radians(60)), 0.0)
    mapped = lit_card(
        tmp_path / "mapped",
        f'<mat type="normalmap" name="card"><material>white</material>{normals}</mat>',
        light,
    )
    assert mapped[8:24, 8:24].mean() == pytest.approx(np.cos(np.radians(30)) / np.pi, rel=1e-3)
    flat = lit_card(
        tmp_path / "flat",
        f'<mat type="normalmap" name="card"><material>white</material>{normals}'
        "<strength>0</strength></mat>",
        light,
    )
    assert flat[8:24, 8:24].mean() == pytest.approx(0.5 / np.pi, rel=1e-3)


def test_a_bump_map_tilts_the_normal_by_the_height_slope(tmp_path: Path) -> None:
    # Height rises along u by `scale` * 64/63 per unit of u across the ramp's texel centres;
    # on the 2-unit-wide card that tilts the normal by atan(slope / 2) toward -x.
    slope = 2 * np.tan(np.radians(30))
    scale = slope * 63 / 64
    light = (-np.sin(np.radians(60)), -np.cos(np.radians(60)), 0.0)
    img = lit_card(
        tmp_path,
        f'<mat type="bumpmap" name="card"><material>white</material><height texture="ramp"/>'
        f"<scale>{scale}</scale></mat>",
        light,
    )
    middle = img[8:24, 12:20]  # u in (0.375, 0.625): inside the ramp's texel centres
    assert middle.mean() == pytest.approx(np.cos(np.radians(30)) / np.pi, rel=2e-3)


# --------------------------------------------------------------------------- alpha masks

BACKDROP = MeshData(
    [[-3, 2, -3], [3, 2, -3], [3, 2, 3], [-3, 2, 3]],
    [[0, 1, 2], [0, 2, 3]],
    name="backdrop",
)


def masked_card(
    folder: Path, opacity: str, lit_by: str, max_depth: int = 5, view: float = 1
) -> np.ndarray:
    """The card in front of a red backdrop; the card's material is a white diffuse under a
    mask whose opacity is `opacity` (a parameter element)."""
    folder.mkdir(parents=True, exist_ok=True)
    write_bmsh(folder / "backdrop.bmsh", BACKDROP)
    left_cut = np.zeros((1, 2, 4), np.float32)
    left_cut[0, 1] = 1  # alpha 0 on the left half, 1 on the right
    write_image(folder / "alpha.exr", left_cut)
    path = card_scene(
        folder,
        '<texture type="image" name="alpha" path="alpha.exr"><channel>a</channel>'
        "<filter>nearest</filter></texture>",
        '<mat type="diffuse" name="white"><color r="1" g="1" b="1"/></mat>'
        '<mat type="diffuse" name="red"><color r="1" g="0" b="0"/></mat>'
        f'<mat type="mask" name="card"><material>white</material>{opacity}</mat>',
    )
    text = path.read_text()
    text = text.replace(
        '<mesh name="card" path="card.bmsh"/>',
        '<mesh name="card" path="card.bmsh"/><mesh name="backdrop" path="backdrop.bmsh"/>',
    )
    text = text.replace(
        "</objects>",
        '<obj name="b"><prim name="backdrop" type="mesh" material="red"/></obj></objects>',
    )
    text = text.replace(
        '<environment type="constant"><color r="1" g="1" b="1"/></environment>', lit_by
    ).replace("<scale>1</scale>", f"<scale>{view}</scale>")
    path.write_text(text)
    return render(load_scene(path), spp=64, max_depth=max_depth)


def test_cut_away_parts_of_a_mask_let_camera_and_shadow_rays_through(tmp_path: Path) -> None:
    # A sun from the camera's side, slanted so the card's shadow falls one unit to the right
    # on the backdrop; the view is widened to [-2, 2] to see beside the card. Direct light only.
    sun = '<lights><light type="directional"><direction x="1" y="2" z="0"/></light></lights>'
    img = masked_card(tmp_path, '<opacity texture="alpha"/>', sun, max_depth=2, view=2)
    lit = 2 / np.sqrt(5) / np.pi  # the backdrop's and the card's cosine to the sun

    def column(x0: int, x1: int) -> np.ndarray:
        return img[10:22, x0:x1].mean(axis=(0, 1))

    np.testing.assert_allclose(column(2, 6), [lit, 0, 0], rtol=1e-3, atol=1e-4)  # beside
    np.testing.assert_allclose(column(10, 14), [lit, 0, 0], rtol=1e-3, atol=1e-4)  # cut half
    np.testing.assert_allclose(column(18, 22), [lit] * 3, rtol=1e-3)  # the opaque half
    np.testing.assert_allclose(column(26, 30), [0, 0, 0], atol=1e-6)  # its shadow


def test_a_half_opaque_surface_blocks_half_of_every_kind_of_ray(tmp_path: Path) -> None:
    sky = '<environment type="constant"><color r="1" g="1" b="1"/></environment>'
    img = masked_card(tmp_path, "<opacity>0.3</opacity>", sky)
    seen = img[8:24, 8:24].mean(axis=(0, 1))
    # Camera rays: 30% white card (albedo 1 under the sky, its back half-hidden by nothing),
    # 70% the red backdrop, which itself sees the sky through the card 70% of the time where
    # the card covers its view: only its red channel reflects.
    assert seen[1] == pytest.approx(0.3, abs=0.03)
    assert 0.3 + 0.7 * 0.5 < seen[0] < 1.0


def png_header(width: int, height: int) -> bytes:
    """A PNG claiming width x height RGB texels, with one row's worth of pixel data."""
    import struct
    import zlib

    def chunk(kind: bytes, body: bytes) -> bytes:
        crc = zlib.crc32(kind + body) & 0xFFFFFFFF
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", crc)

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    row = zlib.compress(b"\0" * (1 + 3 * min(width, 64)))
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", row) + chunk(b"IEND", b"")


@pytest.mark.parametrize(("width", "height"), [(65536, 65536), (0, 0), (4, 4)])
def test_texture_headers_that_lie_are_refused_before_reading(
    tmp_path: Path, width: int, height: int
) -> None:
    path = card_scene(
        tmp_path,
        '<texture type="image" name="t" path="claims.png"/>',
        '<mat type="diffuse" name="card"><color texture="t"/></mat>',
    )
    (tmp_path / "claims.png").write_bytes(png_header(width, height))
    with pytest.raises(SceneError) as error:
        load_scene(path)
    check_error(error.value, path, "<texture", "claims.png")
    if width > 32768:
        # Refused by its header alone (OpenImageIO's own check, or fiiRay's size limit).
        assert "header" in str(error.value) or "texels" in str(error.value), error.value


def test_a_masked_emitter_emits_only_where_it_is_there(tmp_path: Path) -> None:
    """A lamp whose left half is cut away, above a floor: the floor under the cut half gets
    only the light of the opaque half, for light found by sampling the lamp (path, NEE) and by
    hitting it (the floor's bounces; bidir's and the light tracer's light paths)."""
    left_cut = np.zeros((1, 2, 4), np.float32)
    left_cut[0, 1] = 1
    lamp = MeshData(  # facing down (-z) at z = 1, uvs across x
        [[-1, -1, 1], [-1, 1, 1], [1, 1, 1], [1, -1, 1]],
        [[0, 1, 2], [0, 2, 3]],
        uvs=[[0, 0], [0, 1], [1, 1], [1, 0]],
        name="lamp",
    )
    floor = MeshData([[-3, -3, 0], [3, -3, 0], [3, 3, 0], [-3, 3, 0]], [[0, 1, 2], [0, 2, 3]])
    images = {}
    for masked in (True, False):
        folder = tmp_path / str(masked)
        folder.mkdir()
        write_image(folder / "alpha.exr", left_cut)
        write_bmsh(folder / "lamp.bmsh", lamp)
        write_bmsh(folder / "floor.bmsh", floor)
        lamp_material = "cut" if masked else "glow"
        path = write_scene(
            folder,
            geometry='  <mesh name="lamp" path="lamp.bmsh"/><mesh name="floor" path="floor.bmsh"/>',
            settings="""  <renderSettings><imageWidth>16</imageWidth><imageHeight>16</imageHeight>
    <spp>256</spp><integrator>path</integrator><maxDepth>2</maxDepth><threads>2</threads>
    </renderSettings>""",
            environment=None,
            camera="""  <camera><type>orthographic</type><pos x="0" y="0" z="0.5"/>
    <lookAt x="0" y="0" z="0"/><up x="0" y="1" z="0"/><scale>2</scale></camera>""",
            textures='  <textures><texture type="image" name="alpha" path="alpha.exr">'
            "<channel>a</channel><filter>nearest</filter></texture></textures>",
            materials="""  <materials>
    <mat type="diffuse" name="white"><color r="1" g="1" b="1"/></mat>
    <mat type="emitter" name="glow"><radiance r="1" g="1" b="1"/></mat>
    <mat type="mask" name="cut"><material>glow</material><opacity texture="alpha"/></mat>
    </materials>""",
            objects=f"""  <objects>
    <obj name="l"><prim name="lamp" material="{lamp_material}"/></obj>
    <obj name="f"><prim name="floor" material="white"/></obj></objects>""",
        )
        scene = load_scene(path)
        assert scene.info()["lights"] == 1
        images[masked] = {
            integrator: render(scene, integrator=integrator, seed=3)[..., 0]
            for integrator in ("path", "simple", "bidir")
        }
    for integrator, image in images[True].items():
        # Every integrator finds the same light (the camera sits under the lamp, seeing the floor).
        np.testing.assert_allclose(image.mean(), images[True]["path"].mean(), rtol=0.03)
        left, right = image[:, :8].mean(), image[:, 8:].mean()
        assert right > 1.5 * left, (
            integrator,
            left,
            right,
        )  # the lit side is under the opaque half
        full = images[False][integrator]
        assert image.mean() < 0.75 * full.mean()


def test_vertex_colours_are_interpolated_across_each_triangle(tmp_path: Path) -> None:
    # Colours affine in position (red grows with x, green with z), so both triangles of the card
    # interpolate them to the same field: under a white environment each pixel shows the colour
    # at its centre. Written as float PLY colours (linear).
    corners = np.array(QUAD_UV.positions)
    colors = np.stack([(corners[:, 0] + 1) / 2, (corners[:, 2] + 1) / 2, np.full(4, 0.25)], axis=-1)
    write_ply(tmp_path / "card.ply", MeshData(QUAD_UV.positions, QUAD_UV.indices, colors=colors))
    parts = {**CARD_PARTS, "geometry": '  <mesh name="card" path="card.ply"/>'}
    path = write_scene(
        tmp_path,
        **parts,
        textures='  <textures><texture type="vertexColor" name="paint"/></textures>',
        materials='  <materials><mat type="diffuse" name="card"><color texture="paint"/></mat>'
        "</materials>",
    )
    img = render(load_scene(path))[..., :3]
    centre = (np.arange(32) + 0.5) / 32 * 2 - 1  # the orthographic view spans [-1, 1]
    x, z = np.meshgrid(centre, -centre)  # image rows run down from z = 1, columns along +x
    expected = np.stack([(x + 1) / 2, (z + 1) / 2, np.full_like(x, 0.25)], axis=-1)
    inner = (slice(2, 30), slice(2, 30))  # away from the edge the pixel filter blurs
    np.testing.assert_allclose(img[inner], expected[inner], atol=0.03)


def test_ply_vertex_colours_decode_integers_from_srgb_and_refuse_values_outside_one(
    tmp_path: Path,
) -> None:
    vertex = np.array(
        [(0, 0, 0, 255, 128, 0), (1, 0, 0, 0, 0, 0), (0, 1, 0, 10, 200, 255)],
        dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4")]
        + [(c, "u1") for c in ("red", "green", "blue")],
    )
    face = np.array([([0, 1, 2],)], dtype=[("vertex_indices", "<i4", (3,))])
    elements = [
        plyfile.PlyElement.describe(vertex, "vertex"),
        plyfile.PlyElement.describe(face, "face"),
    ]
    plyfile.PlyData(elements).write(str(tmp_path / "bytes.ply"))
    colors = read_ply(tmp_path / "bytes.ply").colors
    assert colors is not None
    encoded = np.array([[255, 128, 0], [0, 0, 0], [10, 200, 255]]) / 255
    np.testing.assert_allclose(colors, srgb_eotf(encoded), rtol=1e-6)

    bright = MeshData(
        [[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], colors=[[0, 0, 0], [2, 0, 0], [0, 0, 0]]
    )
    write_ply(tmp_path / "bright.ply", bright)
    with pytest.raises(SceneError) as error:
        read_ply(tmp_path / "bright.ply")
    assert "vertex 1 has a colour outside [0, 1] (2.0, 0.0, 0.0)" in str(error.value)

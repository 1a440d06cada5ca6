"""The Mitsuba importer's reading of scene files: defaults, $parameters, includes, search paths,
refs, transforms, spectra (against values Mitsuba 3.9.1's scalar_rgb printed), the plugin
mappings, and its errors (file, line, element, the fix)."""

from __future__ import annotations

import math
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest

import fiiray
from fiiray import SceneError
from fiiray.imageio import write_image
from fiiray.meshio.serialized import read_serialized
from fiiray.mitsuba.spectra import emitter_spectrum_to_rgb, spectrum_to_rgb
from fiiray.scene_loader import parse_scene

SENSOR = """
  <sensor type="perspective">
    <float name="fov" value="40"/>
    <transform name="to_world"><lookat origin="0, -5, 1" target="0, 0, 0" up="0, 0, 1"/></transform>
    <film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="24"/>
      <rfilter type="box"/></film>
    <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
  </sensor>
"""
OBJ = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n"


def write(folder: Path, body: str, name: str = "scene.xml", version: str = "3.0.0") -> Path:
    path = folder / name
    path.write_text(f'<scene version="{version}">\n{body}\n</scene>\n')
    return path


def line_of(path: Path, marker: str) -> int:
    text = path.read_text()
    assert marker in text, marker
    return text[: text.index(marker)].count("\n") + 1


def check_error(error: SceneError, file: Path, marker: str | None, *phrases: str) -> None:
    text = str(error)
    assert error.file is not None and Path(error.file) == file, text
    if marker is not None:
        assert error.location is not None, text
        assert error.location.startswith(f"line {line_of(file, marker)},"), text
    for phrase in phrases:
        assert phrase in text, f"{phrase!r} not in {text!r}"


def scene(tmp_path: Path, body: str, **kwargs: object) -> object:
    path = write(tmp_path, '<default name="spp" value="8"/>' + SENSOR + body)
    return parse_scene(path, **kwargs)  # type: ignore[arg-type]


# --------------------------------------------------------------------------- spectra


def test_spectra_match_mitsubas_rgb_conversion() -> None:
    # Printed by Mitsuba 3.9.1 (scalar_rgb) for the same spectra.
    reflectance = spectrum_to_rgb([400, 500, 600, 700], [0.78] * 4, emitter=False)
    np.testing.assert_allclose(reflectance, [0.776368, 0.779809, 0.776029], atol=2e-6)
    radiance = spectrum_to_rgb([400, 500, 600, 700], [0, 8, 15.6, 18.4], emitter=True)
    np.testing.assert_allclose(radiance, [20.7108, 10.8546, 2.77115], rtol=5e-6)
    np.testing.assert_allclose(emitter_spectrum_to_rgb(2.0), [2.40959, 1.89658, 1.81783], rtol=5e-6)
    # Reflectances are clamped to [0, 1], emissions only at 0.
    assert spectrum_to_rgb([400, 700], [1.5, 1.5], emitter=False) == (1.0, 1.0, 1.0)
    assert min(spectrum_to_rgb([500, 600], [1, 1], emitter=True)) == 0.0


def test_spectrum_values_in_context(tmp_path: Path) -> None:
    d = scene(
        tmp_path,
        """<emitter type="constant"><spectrum name="radiance" value="2"/></emitter>
        <shape type="rectangle"><bsdf type="diffuse">
          <spectrum name="reflectance" value="0.3"/></bsdf></shape>""",
    )
    np.testing.assert_allclose(d.environment, [2.40959, 1.89658, 1.81783], rtol=5e-6)
    (material,) = [m for m in d.materials.values() if m.type == "diffuse"]
    assert material.params["color"] == (0.3, 0.3, 0.3)


# --------------------------------------------------------------------------- the reader


def test_defaults_parameters_and_includes(tmp_path: Path) -> None:
    (tmp_path / "parts").mkdir()
    write(
        tmp_path / "parts",
        '<default name="spp" value="99"/><default name="depth" value="5"/>'
        '<integrator type="path"><integer name="max_depth" value="$depth"/></integrator>',
        name="settings.xml",
    )
    path = write(tmp_path, '<include filename="parts/settings.xml"/>' + SENSOR)
    d = parse_scene(path)
    assert (d.settings.spp, d.settings.max_depth, d.format) == (99, 5, "mitsuba")
    assert (d.settings.width, d.settings.height, d.settings.filter) == (32, 24, "box")
    # Caller parameters win over <default>.
    d = parse_scene(path, parameters={"spp": "3"})
    assert d.settings.spp == 3


def test_integrators_map_onto_fiirays(tmp_path: Path) -> None:
    body = '<integrator type="moment"><integrator type="direct"/></integrator>'
    d = scene(tmp_path, body)
    assert (d.settings.integrator, d.settings.max_depth) == ("path", 2)
    d = scene(
        tmp_path, '<integrator type="ptracer"><integer name="max_depth" value="4"/></integrator>'
    )
    assert (d.settings.integrator, d.settings.max_depth) == ("light", 4)


def test_camera_frame_and_fov(tmp_path: Path) -> None:
    d = scene(tmp_path, "")
    camera = d.camera
    assert camera.type == "pinhole"
    np.testing.assert_allclose(camera.params["pos"], (0, -5, 1))
    direction = np.subtract(camera.params["lookAt"], camera.params["pos"])
    np.testing.assert_allclose(direction, np.array([0, 5, -1]) / math.hypot(5, 1))
    # fov 40 along x at 32 x 24: vertical = 2 atan(tan(20 deg) * 24 / 32).
    expected = math.degrees(2 * math.atan(math.tan(math.radians(20)) * 24 / 32))
    assert camera.params["fov"] == pytest.approx(expected)


def test_default_focal_length_is_a_diagonal_fov(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        '<sensor type="perspective"><film type="hdrfilm"><integer name="width" value="64"/>'
        '<integer name="height" value="48"/><rfilter type="box"/></film></sensor>',
    )
    # Mitsuba 3.9.1 reports x_fov 38.18485 for 64 x 48 with the default 50mm.
    x_fov = 38.18484115600586
    vertical = math.degrees(2 * math.atan(math.tan(math.radians(x_fov / 2)) * 48 / 64))
    assert parse_scene(path).camera.params["fov"] == pytest.approx(vertical, rel=1e-6)


def test_transform_operations_compose_in_written_order(tmp_path: Path) -> None:
    d = scene(
        tmp_path,
        """<shape type="rectangle"><transform name="to_world">
             <scale x="2" y="3"/><rotate z="1" angle="90"/><translate x="1" y="2" z="3"/>
           </transform></shape>
           <shape type="cube"><transform name="to_world">
             <matrix value="1 0 0 5  0 1 0 6  0 0 1 7  0 0 0 1"/></transform></shape>""",
    )
    rect, cube = d.instances
    # (1, 0, 0) -> scale (2, 0, 0) -> rotate (0, 2, 0) -> translate (1, 4, 3).
    np.testing.assert_allclose(rect.transform @ [1, 0, 0, 1], [1, 4, 3, 1], atol=1e-12)
    np.testing.assert_allclose(cube.transform[:3, 3], [5, 6, 7])


def test_refs_share_one_material_and_shapegroups_share_meshes(tmp_path: Path) -> None:
    d = scene(
        tmp_path,
        """<bsdf type="diffuse" id="red"><rgb name="reflectance" value="0.8 0.1 0.1"/></bsdf>
        <shape type="shapegroup" id="group">
          <shape type="sphere"><ref id="red"/></shape>
        </shape>
        <shape type="instance"><ref id="group"/></shape>
        <shape type="instance"><ref id="group"/>
          <transform name="to_world"><translate x="3"/></transform></shape>
        <emitter type="point"><point name="position" x="0" y="0" z="5"/></emitter>""",
    )
    assert [i.material for i in d.instances] == ["red", "red"]
    assert len({d.meshes[i.mesh].key for i in d.instances}) == 1
    assert d.materials["red"].params["color"] == (0.8, 0.1, 0.1)
    assert d.instances[1].transform[0, 3] == 3


def test_uv_conventions(tmp_path: Path) -> None:
    (tmp_path / "quad.obj").write_text(OBJ)
    d = scene(
        tmp_path,
        '<shape type="obj"><string name="filename" value="quad.obj"/></shape>'
        '<shape type="rectangle"/>',
    )
    obj, rect = (d.meshes[i.mesh].mesh for i in d.instances)
    # OBJ uvs are used as written (Mitsuba flips v on reading, its bitmaps flip it back).
    np.testing.assert_allclose(obj.uvs, [[0, 0], [1, 0], [1, 1], [0, 1]])
    # Mitsuba's rectangle has uv = ((x+1)/2, (y+1)/2) with v down the image: fiiRay's v = 1 - that.
    np.testing.assert_allclose(rect.uvs[:, 1], (1 - rect.positions[:, 1]) / 2)
    # A mesh without normals gets smooth ones.
    assert obj.normals is not None
    np.testing.assert_allclose(obj.normals, [[0, 0, 1]] * 4, atol=1e-7)


def test_serialized_meshes(tmp_path: Path) -> None:
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype="<f4")
    uvs = np.array([[0, 0], [1, 0], [0, 0.25]], dtype="<f4")
    payload = struct.pack("<I", 0x0002 | 0x1000) + b"tri\0" + struct.pack("<QQ", 3, 1)
    payload += positions.tobytes() + uvs.tobytes() + np.array([0, 1, 2], "<u4").tobytes()
    mesh = struct.pack("<HH", 0x041C, 4) + zlib.compress(payload)
    path = tmp_path / "m.serialized"
    path.write_bytes(mesh + struct.pack("<Q", 0) + struct.pack("<I", 1))
    read = read_serialized(path)
    assert read.mesh.name == "tri" and read.mesh.triangle_count == 1
    np.testing.assert_allclose(read.mesh.uvs, uvs)
    # A header claiming far more than the compressed bytes can hold is refused up front.
    huge = struct.pack("<I", 0x1000) + b"\0" + struct.pack("<QQ", 2**31, 2**31)
    path.write_bytes(struct.pack("<HH", 0x041C, 4) + zlib.compress(huge) + struct.pack("<QI", 0, 1))
    with pytest.raises(SceneError, match="more than the .* compressed bytes can hold"):
        read_serialized(path)


def test_shared_matpreview_serialized_reads() -> None:
    shared = Path(__file__).resolve().parents[2] / "shared" / "mitsuba-tests"
    path = shared / "common" / "meshes" / "matpreview.serialized"
    if not path.exists():
        pytest.fail(f"the shared Mitsuba test data is missing: expected {path}")
    read = read_serialized(path, 0)
    assert read.mesh.triangle_count > 0 and np.isfinite(read.mesh.positions).all()


def test_bsdf_mappings(tmp_path: Path) -> None:
    d = scene(
        tmp_path,
        """<shape type="sphere"><bsdf type="dielectric">
             <string name="int_ior" value="diamond"/></bsdf></shape>
           <shape type="sphere"><bsdf type="twosided"><bsdf type="diffuse"/></bsdf></shape>
           <shape type="sphere"><bsdf type="blendbsdf"><float name="weight" value="0.25"/>
             <bsdf type="diffuse"/><bsdf type="null"/></bsdf></shape>""",
    )
    glass, diffuse, mix = (d.materials[i.material] for i in d.instances)
    assert glass.type == "glass" and glass.params["ior"] == pytest.approx(2.419 / 1.00028)
    assert diffuse.type == "diffuse" and diffuse.params["color"] == (0.5, 0.5, 0.5)
    assert mix.type == "mix" and mix.params["ratio"] == 0.25
    assert d.materials[mix.params["a"]].type == "mask"  # null: rays pass
    assert d.materials[mix.params["b"]].type == "diffuse"


def test_lights(tmp_path: Path) -> None:
    d = scene(
        tmp_path,
        """<emitter type="spot"><rgb name="intensity" value="5"/>
             <float name="cutoff_angle" value="30"/>
             <transform name="to_world"><lookat origin="0,0,3" target="0,0,0" up="0,1,0"/>
             </transform></emitter>
           <emitter type="directional"><vector name="direction" value="0,0,-1"/></emitter>
           <shape type="rectangle"><emitter type="area"><rgb name="radiance" value="4"/>
           </emitter></shape>""",
    )
    spot, sun = d.lights
    np.testing.assert_allclose(spot.params["direction"], (0, 0, -1), atol=1e-12)
    assert spot.params["beamWidth"] == pytest.approx(22.5)  # Mitsuba: 3/4 of the cutoff
    assert sun.params["direction"] == (0.0, 0.0, -1.0)
    emitter = d.materials[d.instances[0].material]
    assert emitter.type == "emitter" and emitter.params["color"] == (0.0, 0.0, 0.0)


def test_a_projector_keeps_its_frame_image_shape_and_irradiance(tmp_path: Path) -> None:
    # A 4 x 2 slide: the frame's aspect is the image's; fov 40 along x (Mitsuba's default);
    # irradiance at unit distance pi * scale * texture.
    write_image(tmp_path / "slide.png", np.full((2, 4, 3), 0.5, np.float32))
    d = scene(
        tmp_path,
        """<emitter type="projector"><float name="scale" value="2"/><float name="fov" value="40"/>
             <texture name="irradiance" type="bitmap"><string name="filename" value="slide.png"/>
             </texture>
             <transform name="to_world"><lookat origin="0,0,3" target="0,0,0" up="0,1,0"/>
             </transform></emitter>
           <shape type="rectangle"/>""",
    )
    (projector,) = d.lights
    p = projector.params
    assert projector.type == "projector"
    assert p["fov"] == pytest.approx(40) and p["aspect"] == 2
    assert p["irradiance"] == pytest.approx((2 * math.pi,) * 3)
    np.testing.assert_allclose(p["direction"], (0, 0, -1), atol=1e-12)
    np.testing.assert_allclose(p["up"], (0, 1, 0), atol=1e-12)
    assert d.textures[p["pattern"].name].type == "image"


def test_an_area_emitter_may_glow_with_a_texture(tmp_path: Path) -> None:
    write_image(tmp_path / "screen.exr", np.full((2, 4, 3), 3.0, np.float32))
    d = scene(
        tmp_path,
        """<shape type="rectangle"><emitter type="area">
             <texture name="radiance" type="bitmap"><string name="filename" value="screen.exr"/>
             </texture></emitter></shape>""",
    )
    emitter = d.materials[d.instances[0].material]
    assert emitter.type == "emitter"
    assert d.textures[emitter.params["radiance"].name].type == "image"
    # It renders: the camera looks at the glowing rectangle.
    image = fiiray.render(fiiray.load_scene(tmp_path / "scene.xml"), spp=1)
    assert image.max() == pytest.approx(3.0, rel=1e-5)


# --------------------------------------------------------------------------- errors


def test_unknown_plugin_names_the_element(tmp_path: Path) -> None:
    path = write(tmp_path, SENSOR + '<shape type="rectangle"><bsdf type="difuse"/></shape>')
    with pytest.raises(SceneError) as error:
        parse_scene(path, parameters={"spp": "4"})
    check_error(error.value, path, '<bsdf type="difuse"', "did you mean 'diffuse'", "imports:")


def test_unsupported_plugin_is_refused_by_name(tmp_path: Path) -> None:
    path = write(tmp_path, SENSOR + '<shape type="rectangle"><bsdf type="principled"/></shape>')
    with pytest.raises(SceneError) as error:
        parse_scene(path, parameters={"spp": "4"})
    check_error(error.value, path, '<bsdf type="principled"', "principled", "not supported")


def test_mesh_attributes_other_than_vertex_colours_are_refused(tmp_path: Path) -> None:
    body = (
        '<shape type="rectangle"><bsdf type="diffuse"><texture type="mesh_attribute" '
        'name="reflectance"><string name="name" value="face_color"/></texture></bsdf></shape>'
    )
    path = write(tmp_path, SENSOR + body)
    with pytest.raises(SceneError) as error:
        parse_scene(path, parameters={"spp": "4"})
    check_error(
        error.value, path, '<texture type="mesh_attribute"', "'face_color' is not supported"
    )


def test_unread_property_is_an_error(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        SENSOR + '<shape type="rectangle"><bsdf type="diffuse">'
        '<rgb name="reflectanse" value="0.5"/></bsdf></shape>',
    )
    with pytest.raises(SceneError) as error:
        parse_scene(path, parameters={"spp": "4"})
    check_error(error.value, path, 'name="reflectanse"', "did you mean 'reflectance'")


def test_bad_value(tmp_path: Path) -> None:
    path = write(
        tmp_path, SENSOR + '<shape type="sphere"><float name="radius" value="big"/></shape>'
    )
    with pytest.raises(SceneError) as error:
        parse_scene(path, parameters={"spp": "4"})
    check_error(error.value, path, 'name="radius"', "'big', not a number")


def test_undefined_parameter(tmp_path: Path) -> None:
    path = write(tmp_path, SENSOR)
    with pytest.raises(SceneError) as error:
        parse_scene(path)
    check_error(error.value, path, 'value="$spp"', "$spp", '<default name="spp"')


def test_include_loop(tmp_path: Path) -> None:
    write(tmp_path, '<include filename="b.xml"/>', name="a.xml")
    write(tmp_path, '<include filename="a.xml"/>', name="b.xml")
    path = write(tmp_path, '<include filename="a.xml"/>' + SENSOR)
    with pytest.raises(SceneError, match="loop") as error:
        parse_scene(path, parameters={"spp": "4"})
    # Reported where the include closes the loop: in b.xml, which includes a.xml again.
    check_error(error.value, tmp_path / "b.xml", "<include", "a.xml -> b.xml -> a.xml")


def test_paths_outside_the_root_are_refused(tmp_path: Path) -> None:
    (tmp_path / "common").mkdir()
    (tmp_path / "common" / "quad.obj").write_text(OBJ)
    (tmp_path / "scenes").mkdir()
    body = '<path value="../common"/>' + SENSOR
    body += '<shape type="obj"><string name="filename" value="quad.obj"/></shape>'
    path = write(tmp_path / "scenes", body)
    with pytest.raises(SceneError) as error:
        parse_scene(path, parameters={"spp": "4"})
    check_error(error.value, path, "<path", "leads outside the scene's folder")
    # With the folder holding both as the root, the search path works.
    d = parse_scene(path, root=tmp_path, parameters={"spp": "4"})
    assert d.meshes[d.instances[0].mesh].mesh.triangle_count == 2
    # An include that escapes is refused too.
    escape = write(tmp_path / "scenes", '<include filename="../../x.xml"/>', name="escape.xml")
    with pytest.raises(SceneError, match="leads outside|not found"):
        parse_scene(escape)


def test_missing_file_and_malformed_xml(tmp_path: Path) -> None:
    path = write(
        tmp_path, SENSOR + '<shape type="ply"><string name="filename" value="no.ply"/></shape>'
    )
    with pytest.raises(SceneError) as error:
        parse_scene(path, parameters={"spp": "4"})
    check_error(error.value, path, 'value="no.ply"', "not found")
    bad = tmp_path / "bad.xml"
    bad.write_text('<scene version="3.0.0"><shape type="cube"></scene>')
    with pytest.raises(SceneError, match="malformed XML"):
        parse_scene(bad)


def test_old_mitsuba_versions_are_refused(tmp_path: Path) -> None:
    path = write(tmp_path, SENSOR, version="0.6.0")
    with pytest.raises(SceneError, match="version '0.6.0' is not supported"):
        parse_scene(path)

"""Numerical stability of rendering: no NaN or Inf may reach the film, whatever the scene.

render_chunk discards non-finite samples and counts them in `nonfinite_samples`, so a NaN from a
BSDF, a light or a camera would silently darken pixels; these tests require that count to be
zero and every buffer to be finite, over every material, both integrators, every camera, extreme
scales, tiny and very bright lights, grazing rays and shading normals that contradict the
geometry. Each scene is also checked to be lit, so a test cannot pass on a black image.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from scene_factory import (  # noqa: E402
    Render,
    apply,
    box,
    compose,
    icosphere,
    make_scene,
    quad,
    render,
    scale,
    translate,
    vertex_normals,
)

Materials = list[tuple[str, dict[str, Any]]]

# The material under test is the last entry; earlier entries are mixture components, referred
# to by their index in the list.
MATERIALS: dict[str, Materials] = {
    "diffuse": [("diffuse", {"color": (0.8, 0.6, 0.4)})],
    "orenNayar": [("orenNayar", {"sigma": 1.2})],
    "orenNayar-smooth": [("orenNayar", {"sigma": 0.0})],
    "perfectSpecular": [("perfectSpecular", {})],
    "glass": [("glass", {"ior": 1.5})],
    "glass-ior10": [("glass", {"ior": 10.0, "color": (0.9, 1.0, 0.8)})],
    "specular": [("specular", {"ior": 1.5})],
    "phong-plastic-0": [("phong", {"exponent": 0})],
    "phong-plastic-1": [("phong", {"exponent": 1})],
    "phong-plastic-1e6": [("phong", {"exponent": 1e6})],
    "phong-metal-0": [
        ("phong", {"exponent": 0, "specularReflection": True, "specularColor": (1, 1, 1)})
    ],
    "phong-metal-1": [("phong", {"exponent": 1, "specularReflection": True})],
    "phong-metal-1e6": [
        ("phong", {"exponent": 1e6, "specularReflection": True, "specularColor": (1, 1, 1)})
    ],
    "mix": [("glass", {}), ("phong", {"exponent": 1e6}), ("mix", {"a": 0, "b": 1, "ratio": 0.3})],
    "fresnelMix": [
        ("perfectSpecular", {}),
        ("orenNayar", {}),
        ("fresnelMix", {"a": 0, "b": 1, "ior": 2.0}),
    ],
    "fresnelMix-nested": [
        ("glass", {}),
        ("diffuse", {}),
        ("mix", {"a": 0, "b": 1}),
        ("phong", {"exponent": 1e6, "specularReflection": True}),
        ("fresnelMix", {"a": 3, "b": 2, "ior": 1.3}),
    ],
}

INTEGRATORS = ["path", "simple"]
SCALES = [1e-3, 1.0, 1e5]

SPHERE = icosphere(3)


def shifted(materials: Materials, k: int) -> Materials:
    """The materials with their mixture references moved by k (they follow k others)."""
    out = []
    for kind, params in materials:
        p = dict(params)
        for key in ("a", "b"):
            if key in p:
                p[key] += k
        out.append((kind, p))
    return out


def sphere_normals(mode: str | None) -> np.ndarray | None:
    """Vertex normals of SPHERE: smooth, or deliberately inconsistent with the geometry."""
    positions, indices = SPHERE
    smooth = vertex_normals(positions, indices)
    rng = np.random.default_rng(31)
    if mode is None:
        return None
    return {
        "smooth": smooth,
        "flipped": -smooth,  # every shading normal points into the surface
        "random": rng.normal(size=smooth.shape),
        # Perpendicular to the surface: the shading frame stands on its side.
        "tangent": np.cross(smooth, unit_rows(rng.normal(size=smooth.shape))),
        # Neighbours disagree in sign, so interpolation passes through zero inside triangles.
        "alternating": smooth * np.where(np.arange(len(smooth)) % 2 == 0, 1.0, -1.0)[:, None],
        "zero": np.zeros_like(smooth),
    }[mode]


def unit_rows(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def room(
    materials: Materials,
    *,
    s: float = 1.0,
    via: str = "mesh",
    camera: str = "pinhole",
    light_size: float = 0.5,
    radiance: float = 10.0,
    normals: str | None = "smooth",
) -> object:
    """A closed room at scale s (centre 2s, -s, s/2) with a ceiling light, and a sphere and a
    block of the material under test. via="instance" keeps the meshes at unit size and puts
    the scale in the instance transforms instead."""
    positions, indices = SPHERE
    h = light_size / 2
    local = [
        (box(inward=True), 0),
        (quad([(-h, 0.98, -h), (h, 0.98, -h), (h, 0.98, h), (-h, 0.98, h)]), 1),
        ((positions * 0.4 + [-0.4, -0.6, 0], indices, sphere_normals(normals)), None),
        (box((0.2, -1, -0.3), (0.7, -0.4, 0.3)), None),
    ]
    m = compose(translate((2 * s, -s, 0.5 * s)), scale(s))
    mats = [("diffuse", {"color": (0.7, 0.7, 0.7)}), ("emitter", {"radiance": (radiance,) * 3})]
    mats += shifted(materials, len(mats))
    tested = len(mats) - 1
    meshes, instances = [], []
    for k, (mesh, material) in enumerate(local):
        if via == "mesh":
            meshes.append((apply(m, mesh[0]), *mesh[1:]))
        else:
            meshes.append(mesh)
        instances.append(
            (k, np.eye(4) if via == "mesh" else m, tested if material is None else material)
        )
    pos = tuple(apply(m, [[0, 0, 0.95]])[0])
    look = tuple(apply(m, [[0, -0.4, 0]])[0])
    cameras = {
        "pinhole": ("pinhole", {"pos": pos, "lookAt": look, "up": (0, 1, 0), "fov": 70}),
        "thinlens": (
            "thinlens",
            {
                "pos": pos,
                "lookAt": look,
                "up": (0, 1, 0),
                "fov": 70,
                "focalLength": 0.05 * s,
                "fstop": 0.5,
            },
        ),
        "orthographic": (
            "orthographic",
            {"pos": pos, "lookAt": look, "up": (0, 1, 0), "scale": 0.9 * s},
        ),
    }
    return make_scene(meshes, instances, mats, camera=cameras[camera]).scene


def assert_clean(r: Render, lit: bool = True) -> None:
    """No sample was NaN/Inf, every buffer is finite, and (if lit) the image is not black."""
    assert r.nonfinite == 0, f"{r.nonfinite} samples were NaN or infinite"
    for name in ("radiance", "weight", "radiance_sq"):
        assert np.isfinite(r.raw[name]).all(), f"{name} has non-finite entries"
    # Box filter: weights are sample counts and radiance is a sum of non-negative values.
    assert (r.raw["weight"] > 0).all() and (r.raw["radiance"] >= 0).all()
    if lit:
        assert r.image.mean() > 0, "the scene renders black, so the test shows nothing"


@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("material", list(MATERIALS))
def test_every_material_renders_finite(material: str, integrator: str) -> None:
    r = render(room(MATERIALS[material]), 24, 24, 16, integrator=integrator)
    assert_clean(r)


@pytest.mark.parametrize("camera", ["pinhole", "thinlens", "orthographic"])
@pytest.mark.parametrize("via", ["mesh", "instance"])
@pytest.mark.parametrize("s", SCALES)
def test_scales_and_cameras_render_finite(s: float, via: str, camera: str) -> None:
    r = render(room(MATERIALS["fresnelMix-nested"], s=s, via=via, camera=camera), 24, 24, 16)
    assert_clean(r)


@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("s", SCALES)
@pytest.mark.parametrize(("light_size", "radiance"), [(1e-4, 1e6), (1e-4, 1.0), (0.5, 1e6)])
def test_tiny_and_bright_lights_render_finite(
    light_size: float, radiance: float, s: float, integrator: str
) -> None:
    """Lights of side 1e-4 (1e-7 at scale 1e-3: area 1e-14, pdf 1e14) and radiance 1e6."""
    r = render(
        room(MATERIALS["phong-plastic-1e6"], s=s, light_size=light_size, radiance=radiance),
        24,
        24,
        16,
        integrator=integrator,
    )
    # A path that has to hit a 1e-4 light by chance almost never does: without next-event
    # estimation the image may be black.
    assert_clean(r, lit=integrator == "path" or light_size > 0.1)


@pytest.mark.parametrize("height", [1e-6, 1e-3])
@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize(
    "material",
    [
        "diffuse",
        "perfectSpecular",
        "glass",
        "glass-ior10",
        "specular",
        "phong-plastic-1e6",
        "phong-metal-1e6",
        "phong-metal-0",
        "orenNayar",
        "mix",
        "fresnelMix",
    ],
)
def test_grazing_camera_rays_over_a_plane(material: str, integrator: str, height: float) -> None:
    """The camera skims a large plane of the material: every hit is at a grazing angle."""
    mats = [("emitter", {"radiance": (5, 5, 5), "twoSided": True})]
    mats += shifted(MATERIALS[material], len(mats))
    size = 100
    plane = quad([(-size, -size, 0), (size, -size, 0), (size, size, 0), (-size, size, 0)])
    light = quad([(-1, 5, 0.5), (1, 5, 0.5), (1, 5, 2.5), (-1, 5, 2.5)])
    scene = make_scene(
        [plane, light],
        [(0, np.eye(4), len(mats) - 1), (1, np.eye(4), 0)],
        mats,
        camera=(
            "pinhole",
            {"pos": (0, -20, height), "lookAt": (0, 0, height), "up": (0, 0, 1), "fov": 10},
        ),
        environment=(0.2, 0.3, 0.4),
    ).scene
    assert_clean(render(scene, 24, 24, 16, integrator=integrator))


def light_inside_scene(case: str) -> object:
    positions, indices = SPHERE
    normals = vertex_normals(positions, indices)
    outside_camera = ("pinhole", {"pos": (0.3, 0.5, 4), "lookAt": (0, 0, 0), "up": (0, 1, 0)})
    emitter = ("emitter", {"radiance": (50, 50, 50), "twoSided": True})
    small_sphere = (positions * 0.2, indices, normals)
    if case == "inside-closed-box":
        # Sealed in: no light can get out; the box is lit by the environment only.
        return make_scene(
            [box(), small_sphere],
            [(0, np.eye(4), 0), (1, np.eye(4), 1)],
            [("diffuse", {}), emitter],
            camera=outside_camera,
            environment=(0.5, 0.5, 0.5),
        ).scene
    if case == "inside-glass-sphere":
        return make_scene(
            [(positions, indices, normals), small_sphere],
            [(0, np.eye(4), 0), (1, np.eye(4), 1)],
            [("glass", {"ior": 1.5}), emitter],
            camera=outside_camera,
        ).scene
    if case == "through-a-wall":
        # A light quad that passes through the wall of a room: half of it is buried.
        light = quad([(-0.3, 0.5, -1.5), (0.3, 0.5, -1.5), (0.3, 0.5, -0.5), (-0.3, 0.5, -0.5)])
        light = (light[0], light[1][:, ::-1].copy())  # facing down into the room
        return make_scene(
            [box(inward=True), light],
            [(0, np.eye(4), 0), (1, np.eye(4), 1)],
            [("diffuse", {}), ("emitter", {"radiance": (20, 20, 20)})],
            camera=(
                "pinhole",
                {"pos": (0, 0, 0.9), "lookAt": (0, 0, -1), "up": (0, 1, 0), "fov": 80},
            ),
        ).scene
    # The camera inside a closed box whose walls all emit and reflect.
    return make_scene(
        [box(inward=True)],
        [(0, np.eye(4), 0)],
        [("emitter", {"radiance": (1, 1, 1), "color": (0.9, 0.9, 0.9)})],
        camera=(
            "pinhole",
            {"pos": (0.1, -0.2, 0.3), "lookAt": (0.5, 0.4, -1), "up": (0, 1, 0), "fov": 80},
        ),
    ).scene


@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize(
    "case", ["inside-closed-box", "inside-glass-sphere", "through-a-wall", "glowing-room"]
)
def test_lights_inside_geometry_render_finite(case: str, integrator: str) -> None:
    assert_clean(render(light_inside_scene(case), 24, 24, 16, integrator=integrator))


@pytest.mark.parametrize(
    "material",
    [
        "diffuse",
        "glass",
        "phong-metal-1e6",
        "phong-plastic-1",
        "specular",
        "fresnelMix",
        "orenNayar",
    ],
)
@pytest.mark.parametrize("normals", ["flipped", "random", "tangent", "alternating", "zero"])
def test_shading_normals_disagreeing_with_geometry_render_finite(
    normals: str, material: str
) -> None:
    for integrator in INTEGRATORS:
        assert_clean(
            render(room(MATERIALS[material], normals=normals), 24, 24, 16, integrator=integrator)
        )


@pytest.mark.parametrize(
    ("camera", "params"),
    [
        ("pinhole", {"fov": 179}),
        ("pinhole", {"fov": 1e-3}),
        ("thinlens", {"fov": 60, "focalLength": 5.0, "fstop": 1e-3, "focusDistance": 1e-6}),
        ("thinlens", {"fov": 60, "focalLength": 1e-9, "fstop": 1e6, "focusDistance": 1e30}),
        ("orthographic", {"scale": 1e-6}),
        ("orthographic", {"scale": 1e6}),
    ],
)
def test_extreme_camera_settings_render_finite(camera: str, params: dict[str, float]) -> None:
    scene = make_scene(
        [box(inward=True), (SPHERE[0] * 0.4, SPHERE[1])],
        [(0, np.eye(4), 0), (1, np.eye(4), 1)],
        [("diffuse", {}), ("emitter", {"radiance": (3, 3, 3), "twoSided": True})],
        camera=(camera, {"pos": (0.1, 0.2, 0.9), "lookAt": (0, 0, 0), "up": (0, 1, 0), **params}),
        environment=(0.1, 0.1, 0.1),
    ).scene
    assert_clean(render(scene, 16, 16, 4))


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_unbounded_depth_in_a_hall_of_mirrors_terminates_finite(integrator: str) -> None:
    # Lossless mirrors keep the path throughput at 1; only Russian roulette ends the paths.
    scene = make_scene(
        [box(inward=True), (SPHERE[0] * 0.2, SPHERE[1])],
        [(0, np.eye(4), 0), (1, np.eye(4), 1)],
        [("perfectSpecular", {"color": (1, 1, 1)}), ("emitter", {"radiance": (1, 1, 1)})],
        camera=("pinhole", {"pos": (0.3, 0.2, 0.9), "lookAt": (0, 0, 0), "up": (0, 1, 0)}),
    ).scene
    assert_clean(render(scene, 16, 16, 4, integrator=integrator, max_depth=-1))

"""Property-based stability tests: random valid scenes and BSDF queries never give NaN, Inf or
negative values.

test_stability.py checks hand-picked extremes; here hypothesis combines them: meshes from the
factories under random transforms (scales from 1e-4 to 1e4, non-uniform, rotated), random
cameras looking at the content, material parameters at and near their limits (ior 1.0001 and up
to 10, Phong exponents 0 to 1e7, Oren-Nayar sigma 0 to 10), tiny and huge emitters and grazing
views, rendered by every integrator through every camera type. The profile is derandomized with
a bounded number of examples, so the run is deterministic and takes well under a minute.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, event, given, settings
from hypothesis import strategies as st
from scene_factory import (
    box,
    compose,
    icosphere,
    jittered_sphere,
    make_scene,
    quad,
    rotate,
    scale,
    translate,
    triangle_soup,
    vertex_normals,
)

from fiiray import _native

# One profile for every test here: derandomize makes each run draw the same examples (no
# flakiness, no example database needed), deadline=None because render times vary with the
# machine's load, and the example counts below bound the total time.
settings.register_profile(
    "fiiray-properties",
    derandomize=True,
    deadline=None,
    database=None,
    print_blob=True,
    # No explain phase: it reruns a failing case hundreds of times to annotate it, which
    # costs more than the whole passing run.
    phases=[Phase.explicit, Phase.reuse, Phase.generate, Phase.shrink],
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
PROFILE = settings.get_profile("fiiray-properties")

SCENE_EXAMPLES = 800
GRAZING_EXAMPLES = 400
BSDF_EXAMPLES = 500

# Built once: the factories are deterministic, and rebuilding per example would dominate.
_SPHERE = icosphere(1)
MESHES: list[tuple[np.ndarray, ...]] = [
    (*_SPHERE, vertex_normals(*_SPHERE)),  # smooth shading normals
    _SPHERE,
    jittered_sphere(1, jitter=0.1, seed=3),
    box(),
    box(inward=True),
    quad([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)]),
    triangle_soup(24, 0.3, seed=5),
]
LIGHT_MESHES = [0, 3, 5]  # a sphere, a box and a quad as emitters

Material = tuple[str, dict[str, Any]]

# ---------------------------------------------------------------------------------- strategies

unit = st.floats(0.0, 1.0)
colors = st.tuples(unit, unit, unit)
# Limits and the values next to them, then anything in range.
iors = st.one_of(
    st.sampled_from([1.0, 1.0001, 1.001, 1.5, 3.0, 3.5, 9.999, 10.0]), st.floats(1, 10)
)
exponents = st.one_of(
    st.sampled_from([0.0, 1e-6, 1.0, 50.0, 1e4, 1e6, 1e7]), st.floats(0, 1e7), st.floats(0, 100)
)
sigmas = st.one_of(st.sampled_from([0.0, 1e-6, 0.3, 3.0, 10.0]), st.floats(0, 10))


alphas = st.one_of(st.sampled_from([0.0, 1e-7, 1e-4, 0.01, 0.3, 1.0]), st.floats(0, 1))
distributions = st.sampled_from(["beckmann", "ggx"])
# Mitsuba's names, and ones with a zero component (AlSb's eta, MgO's k).
metals = st.sampled_from(["none", "Au", "Cu", "AlSb", "MgO"])
MICROFACET = ["conductor", "roughconductor", "roughdielectric", "thindielectric", "plastic",
              "roughplastic"]  # fmt: skip


def microfacet_params(draw: st.DrawFn, kind: str) -> dict[str, Any]:
    params: dict[str, Any] = {"specularReflectance": maybe_textured(draw, draw(colors))}
    if kind in ("conductor", "roughconductor"):
        params["material"] = draw(metals)
    else:
        params["ior"] = draw(iors.filter(lambda x: x >= 1.001))
    if kind in ("roughdielectric", "thindielectric"):
        params["specularTransmittance"] = draw(colors)
    if kind in ("plastic", "roughplastic"):
        params.update(diffuseReflectance=draw(colors), nonlinear=draw(st.booleans()))
    if kind.startswith("rough"):
        params.update(distribution=draw(distributions), sampleVisible=draw(st.booleans()))
        if kind != "roughplastic" and draw(st.booleans()):
            params.update(alphaU=draw(alphas), alphaV=draw(alphas))
        else:
            params["alpha"] = draw(alphas)
    if kind == "roughconductor":
        params["energyCompensation"] = draw(st.booleans())
    return params


@st.composite
def textures(draw: st.DrawFn, channels: int = 3) -> Any:
    """A small random image texture: any size, channels, filter, wrap and mapping."""
    h, w = draw(st.integers(1, 9)), draw(st.integers(1, 9))
    seed = draw(st.integers(0, 2**16))
    pixels = np.random.default_rng(seed).integers(0, 256, (h, w, channels), dtype=np.uint8)
    params = {
        "filter": draw(st.sampled_from(["trilinear", "bilinear", "nearest"])),
        "wrap": draw(st.sampled_from(["repeat", "clamp", "mirror"])),
        "mapping": draw(st.sampled_from(["uv", "spherical", "cylindrical", "planar"])),
        "scaleU": draw(st.sampled_from([1.0, -3.0, 1e-3, 1e3])),
        "rotation": draw(st.floats(-360, 360)),
    }
    return _native.make_texture("image", params, pixels, linear=draw(st.booleans()))


def maybe_textured(draw: st.DrawFn, value: Any) -> Any:
    return draw(textures()) if draw(st.integers(0, 3)) == 0 else value


PRINCIPLED_FACTORS = [
    "metallic",
    "roughness",
    "anisotropic",
    "anisotropicRotation",
    "transmissionWeight",
    "coatWeight",
    "coatRoughness",
    "sheenWeight",
    "sheenRoughness",
]
PRINCIPLED_COLOURS = ["baseColor", "specularTint", "coatTint", "sheenTint"]


def principled_params(draw: st.DrawFn) -> dict[str, Any]:
    """Any subset of the principled inputs, textured or not, at their limits or anywhere between
    (no alpha or emission: a mask or an emitter cannot be mixed or wrapped)."""
    params: dict[str, Any] = {}
    for name in PRINCIPLED_FACTORS:
        if draw(st.booleans()):
            params[name] = maybe_textured(draw, draw(alphas))
    for name in PRINCIPLED_COLOURS:
        if draw(st.booleans()):
            params[name] = maybe_textured(draw, draw(colors))
    if draw(st.booleans()):
        params.update(ior=draw(iors), specularIorLevel=draw(unit))
    if draw(st.booleans()):
        params["coatIor"] = draw(st.sampled_from([1.0, 1.5, 4.0]))
    return params


@st.composite
def base_materials(draw: st.DrawFn) -> Material:
    kind = draw(
        st.sampled_from(
            [
                "diffuse",
                "orenNayar",
                "perfectSpecular",
                "glass",
                "specular",
                "phong",
                *MICROFACET,
                "principled",
            ]
        )  # fmt: skip
    )
    if kind in MICROFACET:
        return kind, microfacet_params(draw, kind)
    if kind == "principled":
        return kind, principled_params(draw)
    params: dict[str, Any] = {"color": maybe_textured(draw, draw(colors))}
    if kind == "orenNayar":
        params["sigma"] = draw(sigmas)
    elif kind in ("glass", "specular"):
        params["ior"] = draw(iors)
    if kind in ("specular", "phong"):
        params["specularColor"] = maybe_textured(draw, draw(colors))
    if kind == "phong":
        params.update(
            exponent=draw(exponents), ior=draw(iors), specularReflection=draw(st.booleans())
        )
    return kind, params


@st.composite
def material_lists(draw: st.DrawFn, offset: int) -> list[Material]:
    """A material and the components it mixes (the last entry is the one to use).

    offset: how many materials precede these in the scene, for the mixes' a/b indices.
    """
    kind = draw(st.sampled_from(["base", "base", "mix", "fresnelMix", "wrapped"]))
    if kind == "base":
        return [draw(base_materials())]
    if kind == "wrapped":
        wrapper = draw(st.sampled_from(["normalmap", "bumpmap", "mask"]))
        params: dict[str, Any] = {"material": offset}
        if wrapper == "normalmap":
            params.update(
                normals=draw(textures()), strength=draw(st.sampled_from([0.0, 1.0, 10.0]))
            )
        elif wrapper == "bumpmap":
            params.update(height=draw(textures(1)), scale=draw(st.sampled_from([1e-3, 1.0, 1e3])))
        else:
            params["opacity"] = draw(st.one_of(unit, textures(1)))
        return [draw(base_materials()), (wrapper, params)]
    a, b = draw(base_materials()), draw(base_materials())
    if kind == "mix":
        ratio = maybe_textured(draw, draw(unit)) if draw(st.booleans()) else draw(unit)
        mix: Material = ("mix", {"a": offset, "b": offset + 1, "ratio": ratio})
    else:
        mix = ("fresnelMix", {"a": offset, "b": offset + 1, "ior": draw(iors)})
    return [a, b, mix]


log_scales = st.sampled_from([1e-4, 1e-2, 1.0, 1e2, 1e4])


@st.composite
def transforms(draw: st.DrawFn, world: float) -> np.ndarray:
    """T R S at world scale: per-axis scales from 1e-3 to 1e2 (relative), any rotation."""
    s = [draw(st.floats(-3, 2).map(lambda e: 10.0**e)) for _ in range(3)]
    if draw(st.booleans()):
        s = [s[0]] * 3
    signs = draw(st.tuples(*[st.sampled_from([1.0, 1.0, -1.0])] * 3))
    axis = draw(st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda a: np.linalg.norm(a) > 1e-3))
    angle = draw(st.floats(-360, 360))
    offset = draw(st.tuples(*[st.floats(-2, 2)] * 3))
    return compose(
        translate(np.multiply(offset, world)),
        rotate(axis, angle),
        scale(np.multiply(s, signs) * world),
    )


@st.composite
def cameras(draw: st.DrawFn, world: float) -> tuple[str, dict[str, Any]]:
    """A camera of any type at 1.5 to 20 world units from the content, looking at it."""
    direction = draw(st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda d: np.linalg.norm(d) > 0.1))
    direction = np.asarray(direction) / np.linalg.norm(direction)
    distance = draw(st.floats(1.5, 20)) * world
    look = np.asarray(draw(st.tuples(*[st.floats(-0.5, 0.5)] * 3))) * world
    pos = look + direction * distance
    up = np.asarray(draw(st.sampled_from([(0, 0, 1), (0, 1, 0), (1, 0, 0), (0.3, -0.2, 0.9)])))
    if np.linalg.norm(np.cross(up, direction)) < 0.05:  # parallel up: the camera is undefined
        up = np.cross(direction, (0.36, 0.48, 0.8))
    kind = draw(st.sampled_from(["pinhole", "thinlens", "orthographic"]))
    params: dict[str, Any] = {"pos": tuple(pos), "lookAt": tuple(look), "up": tuple(up)}
    if kind != "orthographic":
        params["fov"] = draw(st.sampled_from([0.01, 1.0, 40.0, 90.0, 170.0, 179.0]))
    if kind == "thinlens":
        params.update(
            focalLength=draw(st.floats(1e-3, 0.2)) * world,
            fstop=draw(st.sampled_from([0.1, 1.0, 2.8, 22.0])),
            focusDistance=distance * draw(st.floats(0.1, 10)),
        )
    if kind == "orthographic":
        params["scale"] = draw(st.floats(0.1, 10)) * world
    return kind, params


@st.composite
def scenes(draw: st.DrawFn) -> dict[str, Any]:
    world = draw(log_scales)
    # The light first: a tiny (1e-4 of the world) to huge (10x) emitter of radiance 1e-3 to 1e6.
    materials: list[Material] = [
        (
            "emitter",
            {
                "radiance": (draw(st.sampled_from([1e-3, 1.0, 50.0, 1e6])),) * 3,
                "twoSided": draw(st.booleans()),
            },
        )
    ]
    light_size = draw(st.sampled_from([1e-4, 1e-2, 0.3, 10.0])) * world
    light_at = translate(np.asarray(draw(st.tuples(*[st.floats(-3, 3)] * 3))) * world)
    instances = [(draw(st.sampled_from(LIGHT_MESHES)), compose(light_at, scale(light_size)), 0)]
    for _ in range(draw(st.integers(1, 3))):
        mats = draw(material_lists(len(materials)))
        materials += mats
        mesh = draw(st.integers(0, len(MESHES) - 1))
        instances.append((mesh, draw(transforms(world)), len(materials) - 1))
    environment = draw(st.sampled_from([None, (0.0, 0.0, 0.0), (0.2, 0.3, 0.5), (1e3,) * 3]))
    return {
        "instances": instances,
        "materials": materials,
        "camera": draw(cameras(world)),
        "environment": environment,
    }


integrators = st.sampled_from(["path", "simple", "light", "bidir", "pssmlt"])
# Only non-negative filters: Mitchell's negative lobes make negative pixel sums legitimate.
filters = st.sampled_from(["box", "tent", "gaussian"])

# ---------------------------------------------------------------------------------- rendering


def render_and_check(scene: Any, integrator: str, filter_name: str, max_depth: int) -> None:
    """Renders 6x5 pixels at 2 spp on one thread and checks every buffer."""
    width, height = 6, 5
    chunk = _native.render_chunk(
        scene,
        {
            "width": width,
            "height": height,
            "integrator": integrator,
            "filter": filter_name,
            "max_depth": max_depth,
        },
        (0, 0, width, height),
        (0, 2),
        7,
        1,
    )
    assert chunk["nonfinite_samples"] == 0, f"{chunk['nonfinite_samples']} non-finite samples"
    buffers = ["radiance", "weight", "radiance_sq"] + (["splat"] if "splat" in chunk else [])
    for name in buffers:
        values = np.asarray(chunk[name])
        assert np.isfinite(values).all(), f"{name} has non-finite entries"
        assert (values >= 0).all(), f"{name} has negative entries (min {values.min()})"
    assert (chunk["weight"] > 0).all()
    # Shown by --hypothesis-show-statistics: most examples must be lit for the test to mean much.
    lit = chunk["radiance"].sum() > 0 or ("splat" in chunk and chunk["splat"].sum() > 0)
    event("lit" if lit else "black")


@settings(PROFILE, max_examples=SCENE_EXAMPLES)
@given(
    scene=scenes(),
    integrator=integrators,
    filter_name=filters,
    max_depth=st.sampled_from([1, 2, 5, 16]),
)
def test_random_scenes_render_finite_and_non_negative(
    scene: dict[str, Any], integrator: str, filter_name: str, max_depth: int
) -> None:
    built = make_scene(
        MESHES,
        scene["instances"],
        scene["materials"],
        camera=scene["camera"],
        environment=scene["environment"],
        threads=1,
    )
    render_and_check(built.scene, integrator, filter_name, max_depth)


@settings(PROFILE, max_examples=GRAZING_EXAMPLES)
@given(
    materials=material_lists(1),
    world=log_scales,
    height=st.sampled_from([1e-7, 1e-5, 1e-3, 1e-1]),
    camera=st.sampled_from(["pinhole", "thinlens", "orthographic"]),
    integrator=integrators,
)
def test_grazing_views_render_finite_and_non_negative(
    materials: list[Material], world: float, height: float, camera: str, integrator: str
) -> None:
    """A camera just above a large plane, looking along it: every hit is at grazing incidence,
    and light from a lamp low over the far end arrives grazing too."""
    size = 100.0
    plane = quad([(-size, -size, 0), (size, -size, 0), (size, size, 0), (-size, size, 0)])
    lamp = quad([(-1, 5, 1e-3), (1, 5, 1e-3), (1, 5, 2), (-1, 5, 2)])
    params: dict[str, Any] = {
        "pos": (0.0, -20 * world, height * world),
        "lookAt": (0.0, 0.0, height * world),
        "up": (0, 0, 1),
    }
    params.update(
        {
            "pinhole": {"fov": 10.0},
            "thinlens": {"fov": 10.0, "focalLength": 0.05 * world, "fstop": 2.0},
            "orthographic": {"scale": 0.5 * world},
        }[camera]
    )
    world_scale = scale(world)
    built = make_scene(
        [plane, lamp],
        [(0, world_scale, len(materials)), (1, world_scale, 0)],
        [("emitter", {"radiance": (5, 5, 5), "twoSided": True}), *materials],
        camera=(camera, params),
        environment=(0.2, 0.3, 0.4),
        threads=1,
    )
    render_and_check(built.scene, integrator, "box", 8)


# ---------------------------------------------------------------------------------- BSDFs


@st.composite
def directions(draw: st.DrawFn) -> np.ndarray:
    """A unit vector: anywhere on the sphere, or grazing (|z| from 1e-7 up), or at a pole."""
    kind = draw(st.sampled_from(["any", "grazing", "pole"]))
    phi = draw(st.floats(0, 2 * np.pi))
    if kind == "any":
        z = draw(st.floats(-1, 1))
    elif kind == "grazing":
        z = draw(st.sampled_from([1e-7, 1e-6, 1e-4, 1e-2])) * draw(st.sampled_from([1.0, -1.0]))
    else:
        z = draw(st.sampled_from([1.0, -1.0, 1 - 1e-7]))
    r = np.sqrt(max(0.0, 1 - z * z))
    return np.array([r * np.cos(phi), r * np.sin(phi), z], np.float32)


def check_sampling(bsdf: Any, wo: np.ndarray, u: np.ndarray, mode: str, albedo_bound: bool) -> None:
    wi, weight, pdf, delta, valid = bsdf.sample(wo, u, mode=mode)
    for name, values in (("wi", wi), ("weight", weight), ("pdf", pdf)):
        assert np.isfinite(values).all(), f"sample() gave non-finite {name}"
    assert (weight >= 0).all() and (pdf >= 0).all()

    # Sampled directions are unit vectors, and for the non-delta ones the returned weight is
    # eval / pdf: a mismatch biases every estimator that mixes BSDF and light sampling.
    ok = valid & ~delta & (pdf > 0)
    np.testing.assert_allclose(np.linalg.norm(wi[valid], axis=1), 1.0, atol=1e-4)
    if ok.any():
        f = bsdf.eval(wo, wi[ok], mode=mode)
        p = bsdf.pdf(wo, wi[ok], mode=mode)
        assert np.isfinite(f).all() and np.isfinite(p).all()
        np.testing.assert_allclose(p, pdf[ok], rtol=5e-3, atol=1e-6)
        np.testing.assert_allclose(weight[ok], f / pdf[ok][:, None], rtol=5e-3, atol=1e-5)

    if albedo_bound:
        # Directional albedo (mean weight, invalid samples counting 0) is at most 1 + noise.
        w = np.where(valid[:, None], weight, 0.0)
        mean, err = w.mean(axis=0), w.std(axis=0) / np.sqrt(len(w))
        assert (mean <= 1.0 + 4 * err + 2e-3).all(), (mode, mean, err)


SAMPLES = 4096


@settings(PROFILE, max_examples=BSDF_EXAMPLES)
@given(
    material=base_materials(),
    wo=directions(),
    others=st.lists(directions(), min_size=8, max_size=16),
)
def test_bsdf_queries_are_finite_consistent_and_energy_bounded(
    material: Material, wo: np.ndarray, others: list[np.ndarray]
) -> None:
    """sample(), eval() and pdf() in both transport modes. Glass (smooth or rough) in radiance
    mode is exempt from the albedo bound: refraction out of the denser side scales radiance by
    eta^2 (up to 100), which is physical; its importance-mode weights still average to at most 1."""
    bsdf = _native.make_bsdf(*material)
    u = np.random.default_rng(1).random((SAMPLES, 3), dtype=np.float32)
    for mode in ("radiance", "importance"):
        refracts = material[0] in ("glass", "roughdielectric") or (
            material[0] == "principled" and material[1].get("transmissionWeight", 0) != 0
        )
        check_sampling(bsdf, wo, u, mode, albedo_bound=not refracts or mode != "radiance")

    # eval and pdf at arbitrary directions (grazing and back side included) are finite and >= 0.
    query = np.stack(others).astype(np.float32)
    f, p = bsdf.eval(wo, query), bsdf.pdf(wo, query)
    assert np.isfinite(f).all() and np.isfinite(p).all()
    assert (f >= 0).all() and (p >= 0).all()


# Found by the property test above (native bug, see bench/results/stability.md): Blinn-Phong
# seen at grazing incidence and queried near the retro-reflection direction (wi ~ -wo, so the
# half vector wo + wi nearly cancels) returns negative eval() and pdf() values.
PHONG_BACK_SCATTER = [
    # (wo, wi) pairs; float32 components as hypothesis and a scan found them.
    ((5.4030228e-01, 8.4147096e-01, 1.0e-07), (-5.4032397e-01, -8.4145701e-01, 9.6033145e-05)),
    ((5.4030228e-01, 8.4147096e-01, 1.0e-07), (-5.402182e-01, -8.415250e-01, 1.0e-04)),
]


@pytest.mark.parametrize("metal", [False, True])
@pytest.mark.parametrize("exponent", [0.0, 1.0, 100.0])
def test_phong_is_non_negative_near_retro_reflection_at_grazing(
    exponent: float, metal: bool
) -> None:
    bsdf = _native.make_bsdf(
        "phong", {"exponent": exponent, "specularReflection": metal, "specularColor": (1, 1, 1)}
    )
    for wo, wi in PHONG_BACK_SCATTER:
        f = bsdf.eval(np.array(wo, np.float32), np.array([wi], np.float32))
        p = bsdf.pdf(np.array(wo, np.float32), np.array([wi], np.float32))
        assert np.isfinite(f).all() and np.isfinite(p).all()
        assert (f >= 0).all() and (p >= 0).all(), (wo, wi, f, p)

"""The principled material (Blender 4's Principled BSDF): chi-square of its lobe mixture over a
spread of configurations (dielectric, metal, glass, coat, sheen, anisotropic; grazing and
back-side incidence), reciprocity, the albedo bound, the white furnace of the metal and of the
coupled dielectric, what the inputs map to (F0, the edge tint, the ior level, the rotation of
the anisotropy), no NaN at the limits, parameter errors, and a scene file with textured inputs.
test_bsdf_sampling.py's CONFIGS and test_properties.py's strategies cover it too."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from chi2 import check_bsdf_sampler, direction, sidak_alpha, uniform
from test_scene_lights import write_image
from test_scene_loader import write_scene

import fiiray
from fiiray import _native
from fiiray.errors import SceneError
from fiiray.scene_loader import load_scene

SAMPLES = 1_000_000
ALPHA = 0.01

WHITE = (1.0, 1.0, 1.0)
REFLECTIVE = [
    {"baseColor": (0.8, 0.5, 0.3), "roughness": 0.5},
    {"baseColor": (0.9, 0.9, 0.9), "roughness": 0.25, "ior": 1.33, "specularTint": (1, 0.8, 0.6)},
    {
        "metallic": 1.0,
        "baseColor": (0.95, 0.64, 0.54),
        "specularTint": (1, 0.9, 0.8),
        "roughness": 0.3,
    },
    {"metallic": 0.5, "baseColor": (0.6, 0.6, 0.9), "roughness": 0.8},
    {
        "coatWeight": 1.0,
        "coatRoughness": 0.3,
        "coatTint": (0.9, 0.6, 0.3),
        "baseColor": (0.2, 0.5, 0.8),
    },
    {
        "sheenWeight": 1.0,
        "sheenRoughness": 0.3,
        "sheenTint": (1, 0.8, 0.9),
        "baseColor": (0.3, 0.1, 0.1),
    },
    {"anisotropic": 0.8, "anisotropicRotation": 0.1, "metallic": 1.0, "roughness": 0.6},
]
TRANSMISSIVE = [
    {"transmissionWeight": 1.0, "roughness": 0.4, "baseColor": (0.9, 0.8, 0.7)},
    {
        "transmissionWeight": 0.5,
        "roughness": 0.7,
        "ior": 1.33,
        "coatWeight": 0.5,
        "coatRoughness": 0.4,
    },
]
CONFIGS = REFLECTIVE + TRANSMISSIVE
# Polar angles of wo in degrees (> 90: seen from the back, inside for the glass): every
# configuration at 30 degrees, then alternately at grazing incidence and from the back; the
# glass both ways.
CHI2_CASES = (
    [(c, 30.0) for c in CONFIGS]
    + [(c, 87.0 if i % 2 == 0 or c in TRANSMISSIVE else 150.0) for i, c in enumerate(CONFIGS)]
    + [(c, 150.0) for c in TRANSMISSIVE]
)
TESTS = len(CHI2_CASES)


def config_id(c: dict) -> str:
    return "-".join(f"{k}={v}" for k, v in c.items())


def principled(**params: object) -> object:
    return _native.make_bsdf("principled", params)


def albedo(bsdf, theta: float, n: int = 200_000) -> tuple[np.ndarray, np.ndarray]:
    """Mean sampled weight per channel in importance transport (the directional albedo)."""
    _, weight, _, _, valid = bsdf.sample(direction(theta), uniform(n, seed=17), mode="importance")
    w = np.where(valid[:, None], weight, 0.0).astype(np.float64)
    return w.mean(axis=0), w.std(axis=0) / np.sqrt(n)


@pytest.mark.parametrize(
    "config, theta", CHI2_CASES, ids=[f"{t}-{config_id(c)}" for c, t in CHI2_CASES]
)
def test_sampling_matches_pdf(config: dict, theta: float) -> None:
    # Narrow lobes at grazing angles have ridges along the horizon: a finer quadrature there.
    check_bsdf_sampler(
        principled(**config),
        direction(theta),
        uniform(SAMPLES, seed=int(theta * 5) + 1),
        sidak_alpha(ALPHA, TESTS),
        subdivisions=40,
        horizon_subdivisions=384,
    )


@pytest.mark.parametrize("config", REFLECTIVE + TRANSMISSIVE[1:], ids=config_id)
def test_reflection_is_reciprocal(config: dict) -> None:
    # Transmission is not symmetric (radiance scales by eta^2); its reflection is.
    bsdf = principled(**config)
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=(2, 400, 3)).astype(np.float32)
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b /= np.linalg.norm(b, axis=1, keepdims=True)
    b[:, 2] = np.copysign(b[:, 2], a[:, 2])
    for x, y in zip(a, b, strict=True):
        f_xy = bsdf.eval(x, y[None])[0] / abs(y[2])
        f_yx = bsdf.eval(y, x[None])[0] / abs(x[2])
        np.testing.assert_allclose(f_xy, f_yx, rtol=1e-3, atol=1e-6)


@pytest.mark.parametrize("config", CONFIGS, ids=config_id)
def test_albedo_at_most_one(config: dict) -> None:
    bsdf = principled(**{**config, "baseColor": WHITE})
    for theta in (0.0, 40.0, 70.0, 85.0, 89.5, 120.0, 175.0):
        mean, err = albedo(bsdf, theta, 100_000)
        assert (mean <= 1.0 + 4 * err + 1e-3).all(), (theta, mean, err)


# Polar angles of the furnace, both sides of the surface.
FURNACE_ANGLES = [0.0, 30.0, 60.0, 75.0, 85.0, 89.0, 150.0]


def test_white_furnace_of_the_rough_metal() -> None:
    # F0 = 1 and an edge tint of 1: a perfect reflector; Kulla-Conty returns what single
    # scattering loses (a third at roughness 1).
    bsdf = principled(metallic=1.0, baseColor=WHITE, specularTint=WHITE, roughness=1.0)
    kept = np.array([albedo(bsdf, t)[0].mean() for t in FURNACE_ANGLES])
    assert np.all(kept >= 0.99) and np.all(kept <= 1.005), kept


@pytest.mark.parametrize("roughness", [0.0, 0.1, 0.5, 1.0])
def test_white_furnace_of_the_dielectric(roughness: float) -> None:
    # What the specular layer does not reflect the diffuse base does: nearly all of the light.
    bsdf = principled(baseColor=WHITE, roughness=roughness)
    kept = np.array([albedo(bsdf, t)[0].mean() for t in FURNACE_ANGLES])
    assert np.all(kept >= 0.99) and np.all(kept <= 1.003), (roughness, kept)


def test_inputs_map_as_blender_defines_them() -> None:
    wo = direction(0.0)
    # A smooth metal at normal incidence reflects its base colour (F0).
    base = (0.9, 0.6, 0.3)
    metal = principled(metallic=1.0, baseColor=base, roughness=0.0)
    np.testing.assert_allclose(albedo(metal, 0.0)[0], base, rtol=2e-3)
    # The edge tint darkens reflection near 82 degrees only.
    plain = principled(metallic=1.0, baseColor=WHITE, roughness=0.05)
    tinted = principled(metallic=1.0, baseColor=WHITE, specularTint=(1, 0.5, 0.5), roughness=0.05)
    assert albedo(tinted, 0.0)[0] == pytest.approx(albedo(plain, 0.0)[0], abs=2e-3)
    edge = albedo(tinted, 82.0)[0]
    assert edge[0] > 0.97 and edge[1] < 0.85 and edge[2] < 0.85, edge
    # A black dielectric reflects F0 = 0.04 (ior 1.5) at normal incidence, scaled by 2 x the
    # ior level; level 0 removes the reflection.
    for level, f0 in ((0.5, 0.04), (1.0, 0.08), (0.0, 0.0)):
        black = principled(baseColor=(0, 0, 0), roughness=0.0, specularIorLevel=level)
        np.testing.assert_allclose(albedo(black, 0.0)[0], f0, atol=1e-3)
    # Specular tint scales the dielectric's F0.
    red = principled(baseColor=(0, 0, 0), roughness=0.0, specularTint=(1, 0, 0))
    np.testing.assert_allclose(albedo(red, 0.0)[0], (0.04, 0, 0), atol=1e-3)
    # A quarter turn of the anisotropy is the lobe turned by 90 degrees about the normal.
    wi = np.array([direction(40.0, phi) for phi in np.linspace(0, 6, 25)], np.float32)
    quarter = principled(metallic=1.0, anisotropic=1.0, anisotropicRotation=0.25)
    unturned = principled(metallic=1.0, anisotropic=1.0)
    turn = np.array([[0, 1, 0], [-1, 0, 0], [0, 0, 1]], np.float32)  # by -90 degrees
    wo = direction(50.0, 1.0)
    np.testing.assert_allclose(
        quarter.eval(wo, wi), unturned.eval(turn @ wo, wi @ turn.T), rtol=1e-4, atol=1e-7
    )
    # Glass transmits sqrt(baseColor) per interface: the base colour through a slab.
    glass = principled(transmissionWeight=1.0, baseColor=(0.25, 0.25, 0.25), roughness=0.0)
    _, weight, _, _, valid = glass.sample(direction(0.0), uniform(1000, 2), mode="importance")
    through = valid & (weight.max(axis=1) > 0) & (weight.max(axis=1) < 0.9)
    assert through.any()


@pytest.mark.parametrize("roughness", [0.0, 1e-7, 1.0])
def test_no_nan_at_the_limits(roughness: float) -> None:
    rng = np.random.default_rng(5)
    wi = rng.normal(size=(2000, 3)).astype(np.float32)
    wi[:200, 2] = 0.0  # exactly 90 degrees
    wi /= np.linalg.norm(wi, axis=1, keepdims=True)
    for params in [{}, *CONFIGS]:
        bsdf = principled(**{**params, "roughness": roughness, "coatRoughness": roughness})
        for wo in (direction(0.0), direction(89.9), direction(90.0), direction(179.0), wi[0]):
            for mode in ("radiance", "importance"):
                f, pdf = bsdf.eval(wo, wi, mode=mode), bsdf.pdf(wo, wi, mode=mode)
                assert np.isfinite(f).all() and (f >= 0).all(), (params, wo)
                assert np.isfinite(pdf).all() and (pdf >= 0).all(), (params, wo)
                s_wi, weight, s_pdf, _, valid = bsdf.sample(wo, uniform(4000, 9), mode=mode)
                assert np.isfinite(s_wi[valid]).all() and np.isfinite(weight[valid]).all()
                assert (weight[valid] >= 0).all() and (s_pdf[valid] > 0).all(), (params, wo)


def test_bad_parameters_are_rejected() -> None:
    with pytest.raises(ValueError, match="'metallic' is 1.5; it must lie in \\[0, 1\\]"):
        principled(metallic=1.5)
    with pytest.raises(ValueError, match="'coatIor' is 5; it must lie in \\[1, 4\\]"):
        principled(coatIor=5.0)
    with pytest.raises(ValueError, match="'baseColor' has component"):
        principled(baseColor=(2, 0, 0))
    with pytest.raises(ValueError, match="unknown parameter 'subsurfaceWeight'"):
        principled(subsurfaceWeight=0.5)
    with pytest.raises(ValueError, match="'ior' cannot be a texture"):
        principled(ior=_native.make_texture("constant", {}))


def principled_scene(folder: Path, materials: str) -> Path:
    """The loader tests' scene (a triangle of material `white`, a quad of `lamp`) with an
    albedo and a roughness image texture."""
    folder.mkdir(parents=True, exist_ok=True)
    write_image(folder / "albedo.png", np.full((4, 4, 3), 200, np.uint8), "uint8")
    write_image(folder / "rough.png", np.full((4, 4, 1), 128, np.uint8), "uint8")
    textures = """  <textures><texture type="image" name="albedo" path="albedo.png"/>
    <texture type="image" name="rough" path="rough.png" colorSpace="linear"/></textures>"""
    return write_scene(folder, materials=f"  <materials>{materials}</materials>", textures=textures)


def test_a_scene_file_with_textured_principled_inputs(tmp_path: Path) -> None:
    materials = """
    <mat type="principled" name="white"><baseColor texture="albedo"/>
      <roughness texture="rough"/><metallic>0.2</metallic><coatWeight>0.5</coatWeight>
      <sheenWeight>0.3</sheenWeight><anisotropic>0.5</anisotropic><alpha>0.7</alpha></mat>
    <mat type="principled" name="lamp"><emissionColor r="1" g="0.5" b="0.2"/>
      <emissionStrength>4</emissionStrength><transmissionWeight>1</transmissionWeight></mat>"""
    scene = load_scene(principled_scene(tmp_path, materials))
    info = scene.info()
    assert info["textures"] == 2
    assert info["lights"] == 2  # the emissive quad's two triangles are area lights
    img = fiiray.render(scene, spp=2, width=32, height=24)
    assert np.isfinite(img).all() and (img >= 0).all() and img.max() > 0
    bad = materials.replace("<alpha>0.7</alpha>", "").replace(
        "<emissionStrength>4</emissionStrength>",
        "<emissionStrength>4</emissionStrength><alpha>0.5</alpha>",
    )
    with pytest.raises(SceneError, match="'alpha' and 'emissionStrength' cannot be combined"):
        load_scene(principled_scene(tmp_path / "bad", bad))
    typo = materials.replace("<metallic>", "<metalic>").replace("</metallic>", "</metalic>")
    with pytest.raises(SceneError, match="did you mean <metallic>"):
        load_scene(principled_scene(tmp_path / "typo", typo))

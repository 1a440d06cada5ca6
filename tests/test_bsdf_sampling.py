"""Every non-delta BSDF: sample() matches pdf(), weights are f cos / pdf, pdfs integrate to at most
one, albedo never exceeds one, and f is reciprocal."""

import numpy as np
import pytest
from chi2 import chi2_test, config_id, direction, sidak_alpha, uniform

from fiiray import _native

SAMPLES = 1_000_000
ALPHA = 0.01

# (type, params): non-delta BSDFs and BSDFs with a delta lobe beside a non-delta one.
CONFIGS = [
    ("diffuse", {"color": (0.8, 0.5, 0.2)}),
    ("orenNayar", {"color": (0.9, 0.9, 0.9), "sigma": 0.0}),
    ("orenNayar", {"color": (0.9, 0.9, 0.9), "sigma": 0.5}),
    ("orenNayar", {"color": (0.9, 0.9, 0.9), "sigma": 3.0}),
    ("phong", {"exponent": 0.0, "specularReflection": True, "specularColor": (1, 1, 1)}),
    ("phong", {"exponent": 1.0, "specularReflection": True, "specularColor": (1, 1, 1)}),
    ("phong", {"exponent": 20.0, "specularReflection": True, "specularColor": (0.9, 0.8, 0.7)}),
    ("phong", {"exponent": 200.0, "specularReflection": True, "specularColor": (1, 1, 1)}),
    ("phong", {"exponent": 30.0, "color": (0.6, 0.3, 0.2), "specularColor": (1, 1, 1)}),
    ("phong", {"exponent": 5.0, "color": (0.9, 0.9, 0.9), "ior": 3.0}),
    ("specular", {"color": (0.7, 0.7, 0.7), "ior": 1.5}),
    ("roughconductor", {"alpha": 0.05, "distribution": "ggx", "material": "Au"}),
    ("roughconductor", {"alpha": 0.3}),
    ("roughconductor", {"alpha": 1.0, "distribution": "ggx"}),
    ("roughconductor", {"alphaU": 0.1, "alphaV": 0.5, "energyCompensation": False}),
    ("roughdielectric", {"alpha": 0.3, "distribution": "ggx"}),
    ("roughdielectric", {"alpha": 0.6, "ior": 1.33}),
    ("roughplastic", {"alpha": 0.3, "diffuseReflectance": (0.8, 0.4, 0.2)}),
    ("plastic", {"nonlinear": True, "diffuseReflectance": (0.9, 0.9, 0.9)}),
    (
        "principled",
        {"baseColor": (0.8, 0.4, 0.2), "metallic": 0.3, "coatWeight": 0.5, "coatRoughness": 0.5},
    ),
    ("principled", {"transmissionWeight": 0.7, "roughness": 0.6, "sheenWeight": 0.5}),
    ("principled", {"metallic": 1.0, "anisotropic": 0.6, "roughness": 0.7}),
]
# Outgoing directions by polar angle in degrees; > 90 means seen from the back side.
WO_ANGLES = [5.0, 45.0, 80.0, 135.0]
TESTS = len(CONFIGS) * len(WO_ANGLES)


@pytest.mark.parametrize("config", CONFIGS, ids=config_id)
@pytest.mark.parametrize("theta", WO_ANGLES)
def test_sampling_matches_pdf(config: tuple[str, dict], theta: float) -> None:
    bsdf = _native.make_bsdf(*config)
    wo = direction(theta)
    wi, weight, pdf, delta, valid = bsdf.sample(wo, uniform(SAMPLES, seed=int(theta * 7) + 1))
    ok = valid & ~delta
    result = chi2_test(wi[ok], SAMPLES, lambda d: bsdf.pdf(wo, d))
    assert result.pdf_integral <= 1.0 + 2e-3
    assert result.p_value > sidak_alpha(ALPHA, TESTS), result

    # Returned pdf and weight agree with pdf() and eval() / pdf().
    sel = np.flatnonzero(ok)[:20000]
    np.testing.assert_allclose(pdf[sel], bsdf.pdf(wo, wi[sel]), rtol=2e-3)
    expected_weight = bsdf.eval(wo, wi[sel]) / pdf[sel][:, None]
    np.testing.assert_allclose(weight[sel], expected_weight, rtol=2e-3, atol=1e-6)


@pytest.mark.parametrize("config", CONFIGS, ids=config_id)
def test_albedo_at_most_one(config: tuple[str, dict]) -> None:
    # The mean sampled weight estimates the directional albedo, delta lobes included. Importance
    # transport: radiance refracted out of a denser medium is scaled up by eta^2, not created.
    bsdf = _native.make_bsdf(*config)
    # Both sides: opaque BSDFs reflect on whichever side they are seen from.
    for theta in [*np.linspace(0.0, 89.5, 12), 95.0, 120.0, 150.0, 179.0]:
        wo = direction(theta)
        _, weight, _, _, valid = bsdf.sample(wo, uniform(200_000, seed=3), mode="importance")
        w = np.where(valid[:, None], weight, 0.0).max(axis=1)
        mean, err = w.mean(), w.std() / np.sqrt(len(w))
        assert mean <= 1.0 + 4 * err + 1e-4, (theta, mean, err)


@pytest.mark.parametrize("config", CONFIGS, ids=config_id)
def test_reciprocity(config: tuple[str, dict]) -> None:
    bsdf = _native.make_bsdf(*config)
    rng = np.random.default_rng(11)
    for _ in range(200):
        a, b = rng.normal(size=(2, 3)).astype(np.float32)
        a /= np.linalg.norm(a)
        b /= np.linalg.norm(b)
        b[2] = np.copysign(b[2], a[2])  # same side: reflection
        f_ab = bsdf.eval(a, b[None])[0] / abs(b[2])
        f_ba = bsdf.eval(b, a[None])[0] / abs(a[2])
        np.testing.assert_allclose(f_ab, f_ba, rtol=1e-3, atol=1e-6)


def test_delta_bsdfs_conserve_energy() -> None:
    # Mirror returns its tint; glass splits reflectance and transmittance by Fresnel (importance).
    mirror = _native.make_bsdf("perfectSpecular", {"color": (0.9, 0.8, 0.7)})
    wo = direction(30)
    wi, weight, pdf, delta, valid = mirror.sample(wo, uniform(10, seed=1))
    assert valid.all() and delta.all()
    np.testing.assert_allclose(wi, np.tile([-wo[0], -wo[1], wo[2]], (10, 1)), atol=1e-6)
    np.testing.assert_allclose(weight, np.tile([0.9, 0.8, 0.7], (10, 1)), rtol=1e-6)

    glass = _native.make_bsdf("glass", {"ior": 1.5})
    for theta in (0.0, 30.0, 60.0, 89.0, 150.0, 170.0):
        _, weight, _, delta, valid = glass.sample(
            direction(theta), uniform(100_000, 5), mode="importance"
        )
        assert valid.all() and delta.all()
        np.testing.assert_allclose(weight.mean(), 1.0, rtol=1e-6)


def test_glass_total_internal_reflection() -> None:
    glass = _native.make_bsdf("glass", {"ior": 1.5})
    # From inside at 60 degrees (beyond the critical angle of 41.8) everything reflects.
    wo = direction(180 - 60)
    wi, _, _, _, valid = glass.sample(wo, uniform(1000, 2))
    assert valid.all()
    assert (wi[:, 2] < 0).all()


def test_glass_refraction_follows_snell() -> None:
    glass = _native.make_bsdf("glass", {"ior": 1.5})
    wo = direction(40)
    u = uniform(1000, 4)
    u[:, 0] = 0.999  # past the Fresnel reflectance: refraction
    wi, weight, _, _, valid = glass.sample(wo, u)
    assert valid.all()
    sin_o = np.hypot(wo[0], wo[1])
    np.testing.assert_allclose(np.hypot(wi[:, 0], wi[:, 1]), sin_o / 1.5, rtol=1e-5)
    # Radiance is compressed into the denser medium: scaled by 1 / eta^2.
    np.testing.assert_allclose(weight, 1 / 1.5**2, rtol=1e-5)


def test_bad_parameters_are_rejected() -> None:
    with pytest.raises(ValueError, match="unknown material type 'difuse'"):
        _native.make_bsdf("difuse", {})
    with pytest.raises(ValueError, match="unknown parameter 'colour'"):
        _native.make_bsdf("diffuse", {"colour": (1, 1, 1)})
    with pytest.raises(ValueError, match="'color'.*\\[0, 1\\]"):
        _native.make_bsdf("diffuse", {"color": (1.5, 0, 0)})
    with pytest.raises(ValueError, match="'ior'"):
        _native.make_bsdf("glass", {"ior": 0.5})
    with pytest.raises(ValueError, match="'color' must be an \\(r, g, b\\) triple"):
        _native.make_bsdf("diffuse", {"color": "red"})
    with pytest.raises(ValueError, match="'color' must be"):
        _native.make_bsdf("diffuse", {"color": (1, 0)})

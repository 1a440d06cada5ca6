"""The microfacet materials (roughconductor, roughdielectric, roughplastic) and their smooth
siblings (conductor, thindielectric, plastic): the distributions' normalisation and visible-normal
identity, chi-square of every non-delta lobe at low, medium and full roughness, anisotropic and at
grazing incidence, the white furnace with and without energy compensation, the delta lobes'
energy, no NaN at the limits, and parameter errors. test_bsdf_sampling.py's CONFIGS cover
reciprocity and albedo at its angles."""

from __future__ import annotations

import numpy as np
import pytest
from chi2 import check_bsdf_sampler, chi2_test, config_id, direction, sidak_alpha, uniform

from fiiray import _native

SAMPLES = 300_000
ALPHA = 0.01

# (type, params) of the non-delta microfacet lobes under test.
CHI2_CONFIGS = [
    ("roughconductor", {"alpha": 0.05, "distribution": "ggx"}),
    ("roughconductor", {"alpha": 0.3, "distribution": "ggx"}),
    ("roughconductor", {"alpha": 1.0, "distribution": "ggx", "material": "Au"}),
    ("roughconductor", {"alpha": 0.05}),
    ("roughconductor", {"alpha": 1.0, "material": "Cu"}),
    ("roughconductor", {"alphaU": 0.05, "alphaV": 0.5, "distribution": "ggx"}),
    ("roughconductor", {"alphaU": 0.4, "alphaV": 0.1}),
    ("roughconductor", {"alpha": 0.3, "sampleVisible": False, "energyCompensation": False}),
    ("roughdielectric", {"alpha": 0.05, "distribution": "ggx"}),
    ("roughdielectric", {"alpha": 0.3, "distribution": "ggx"}),
    ("roughdielectric", {"alpha": 1.0}),
    ("roughdielectric", {"alphaU": 0.1, "alphaV": 0.4, "distribution": "ggx", "ior": 1.33}),
    ("roughdielectric", {"alpha": 0.3, "sampleVisible": False}),
    ("roughplastic", {"alpha": 0.05, "distribution": "ggx"}),
    ("roughplastic", {"alpha": 1.0, "diffuseReflectance": (0.9, 0.5, 0.1)}),
    ("plastic", {"diffuseReflectance": (0.2, 0.6, 0.9), "ior": 1.7}),
]
# Polar angles of wo in degrees: > 90 is seen from the back (inside, for the dielectric).
ANGLES = [30.0, 87.0, 150.0]
TESTS = len(CHI2_CONFIGS) * len(ANGLES)


# ------------------------------------------------------------------------ the distributions


def _hemisphere(n_theta: int = 2000, n_phi: int = 512) -> tuple[np.ndarray, np.ndarray]:
    """Directions of the upper hemisphere and their solid angles; theta = (pi/2) s^2 puts the
    nodes close together around the normal, where narrow lobes live."""
    s = (np.arange(n_theta) + 0.5) / n_theta
    theta = 0.5 * np.pi * s**2
    dtheta = np.pi * s / n_theta
    phi = (np.arange(n_phi) + 0.5) * 2 * np.pi / n_phi
    t, p = np.meshgrid(theta, phi, indexing="ij")
    d = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1).reshape(-1, 3)
    area = (np.sin(t) * dtheta[:, None] * (2 * np.pi / n_phi)).ravel()
    return d.astype(np.float32), area


DISTRIBUTIONS = [
    (kind, ax, ay)
    for kind in ("ggx", "beckmann")
    for ax, ay in [(0.05, 0.05), (0.3, 0.3), (1.0, 1.0), (0.1, 0.5)]
]


@pytest.mark.parametrize("kind, ax, ay", DISTRIBUTIONS)
def test_distribution_is_normalised_and_g1_is_its_visible_identity(kind, ax, ay) -> None:
    mf = _native.Microfacet(kind, ax, ay)
    m, area = _hemisphere()
    d = mf.D(m).astype(np.float64)
    # int D(m) cos(theta_m) dm = 1: GGX's long tail leaves a little beyond the grid's resolution.
    assert np.sum(d * m[:, 2] * area) == pytest.approx(1.0, abs=2e-3)
    # int G1(wo) max(0, wo.m) D(m) dm = cos(theta_o): the visible normals' projected area.
    for theta in (0.0, 45.0, 80.0, 89.0):
        wo = direction(theta)
        g1 = float(mf.G1(wo[None])[0])
        projected = np.sum(g1 * np.maximum(0.0, m @ wo) * d * area)
        assert projected == pytest.approx(wo[2], rel=3e-3, abs=2e-4), theta


@pytest.mark.parametrize("kind, ax, ay", DISTRIBUTIONS)
def test_visible_normals_follow_their_density(kind, ax, ay) -> None:
    mf = _native.Microfacet(kind, ax, ay)
    for theta in (0.0, 60.0, 88.0):
        wo = direction(theta)
        m = mf.sample_visible(wo, uniform(SAMPLES, seed=int(theta) + 5))
        result = chi2_test(m, SAMPLES, lambda d, wo=wo: mf.visible_pdf(wo, d), subdivisions=48)
        assert result.p_value > sidak_alpha(ALPHA, 3 * len(DISTRIBUTIONS)), (theta, result)


# ------------------------------------------------------------------------------ the lobes


@pytest.mark.parametrize("config", CHI2_CONFIGS, ids=config_id)
@pytest.mark.parametrize("theta", ANGLES)
def test_sampling_matches_pdf(config: tuple[str, dict], theta: float) -> None:
    # Narrow lobes at grazing angles have ridges along the horizon: a finer quadrature there.
    check_bsdf_sampler(
        _native.make_bsdf(*config),
        direction(theta),
        uniform(SAMPLES, seed=int(theta * 3) + 2),
        sidak_alpha(ALPHA, TESTS),
        subdivisions=48,
        horizon_subdivisions=512,
    )


def _albedo(bsdf, theta: float, n: int = 200_000, mode: str = "importance") -> tuple[float, float]:
    _, weight, _, _, valid = bsdf.sample(direction(theta), uniform(n, seed=17), mode=mode)
    w = np.where(valid[:, None], weight, 0.0).mean(axis=1).astype(np.float64)
    return float(w.mean()), float(w.std() / np.sqrt(n))


FURNACE_ANGLES = [0.0, 30.0, 60.0, 75.0, 85.0]


@pytest.mark.parametrize("distribution", ["ggx", "beckmann"])
def test_white_furnace_with_and_without_energy_compensation(distribution: str) -> None:
    # A perfect reflector (material none: F = 1) at alpha = 1 keeps all of its energy only with
    # the multiple-scattering term; single scattering alone loses a third (GGX) to a half (Beckmann)
    # at normal incidence.
    params = {"alpha": 1.0, "distribution": distribution}
    compensated = _native.make_bsdf("roughconductor", params)
    single = _native.make_bsdf("roughconductor", {**params, "energyCompensation": False})
    cos = np.cos(np.radians(FURNACE_ANGLES))
    with_comp = np.array([_albedo(compensated, t)[0] for t in FURNACE_ANGLES])
    without = np.array([_albedo(single, t)[0] for t in FURNACE_ANGLES])
    assert np.all(with_comp >= 0.99) and np.all(with_comp <= 1.005), with_comp
    assert without[0] < 0.9 and np.average(without, weights=cos) < 0.9, without


def test_rough_dielectric_loses_only_what_single_scattering_loses() -> None:
    # Tints 1, importance transport: reflection + transmission <= 1, nearly 1 when smooth. Rough
    # total internal reflection loses much (Mitsuba 3's roughdielectric: 0.64 at 120 degrees).
    for alpha, floor in ((0.05, 0.95), (0.5, 0.6)):
        bsdf = _native.make_bsdf("roughdielectric", {"alpha": alpha, "distribution": "ggx"})
        for theta in (0.0, 45.0, 80.0, 120.0, 170.0):
            mean, err = _albedo(bsdf, theta)
            assert floor <= mean <= 1.0 + 4 * err + 1e-4, (alpha, theta, mean)


def test_rough_dielectric_radiance_scales_by_eta_squared() -> None:
    bsdf = _native.make_bsdf("roughdielectric", {"alpha": 0.3, "ior": 1.5})
    wo = direction(30.0)
    wi = direction(160.0, phi=0.3 + np.pi)[None]
    radiance, importance = bsdf.eval(wo, wi), bsdf.eval(wo, wi, mode="importance")
    np.testing.assert_allclose(radiance * 1.5**2, importance, rtol=1e-5)


def test_smooth_delta_lobes() -> None:
    # Thin sheet: R' + T' = 1 with the straight-through direction; the reflectance of two
    # interfaces with their interreflections, 2R / (1 + R), at normal incidence R = 0.04.
    thin = _native.make_bsdf("thindielectric", {"ior": 1.5})
    wo = direction(0.0)
    wi, weight, pdf, delta, valid = thin.sample(wo, uniform(100_000, seed=3))
    assert valid.all() and delta.all()
    reflected = wi[:, 2] > 0
    assert reflected.mean() == pytest.approx(2 * 0.04 / 1.04, abs=3e-3)
    np.testing.assert_allclose(wi[~reflected], np.tile(-wo, ((~reflected).sum(), 1)), atol=1e-6)
    np.testing.assert_allclose(weight, 1.0)
    # Conductor at normal incidence: ((n - 1)^2 + k^2) / ((n + 1)^2 + k^2); none: a perfect mirror.
    eta, k = np.array([0.2, 0.9, 1.1]), np.array([3.9, 2.4, 2.1])
    metal = _native.make_bsdf("conductor", {"eta": tuple(eta), "k": tuple(k)})
    _, weight, _, delta, _ = metal.sample(wo, uniform(1, seed=1))
    expected = ((eta - 1) ** 2 + k**2) / ((eta + 1) ** 2 + k**2)
    np.testing.assert_allclose(weight[0], expected, rtol=1e-5)
    for material in ("none", "Au"):
        bsdf = _native.make_bsdf("conductor", {"material": material})
        _, weight, _, _, _ = bsdf.sample(direction(50.0), uniform(1, seed=1))
        assert (weight <= 1.0).all() and (weight > 0.3).all()
    _, weight, _, _, _ = _native.make_bsdf("conductor", {}).sample(wo, uniform(1, seed=1))
    np.testing.assert_allclose(weight, 1.0, rtol=1e-6)
    # Smooth plastic: the coat reflects F = 0.04 at normal incidence, with the chosen lobe's
    # probability divided out; the base's light in the rest.
    plastic = _native.make_bsdf("plastic", {"ior": 1.5, "diffuseReflectance": (1.0, 1.0, 1.0)})
    mean, err = _albedo(plastic, 0.0)
    assert mean == pytest.approx(1.0, abs=4 * err + 2e-3)


ALL_TYPES = [
    ("roughconductor", {}),
    ("roughconductor", {"distribution": "ggx", "material": "Ag"}),
    ("roughdielectric", {}),
    ("roughdielectric", {"distribution": "ggx"}),
    ("roughplastic", {}),
    ("roughplastic", {"distribution": "ggx"}),
    ("conductor", {"material": "Cr"}),
    ("thindielectric", {}),
    ("plastic", {}),
]


@pytest.mark.parametrize("config", ALL_TYPES, ids=config_id)
def test_no_nan_at_the_limits(config: tuple[str, dict]) -> None:
    kind, params = config
    rng = np.random.default_rng(5)
    wi = rng.normal(size=(2000, 3)).astype(np.float32)
    wi /= np.linalg.norm(wi, axis=1, keepdims=True)
    wi[:200, 2] = 0.0  # exactly 90 degrees
    wi[:200] /= np.linalg.norm(wi[:200], axis=1, keepdims=True)
    alphas = [0.0, 1e-7, 1e-4, 1.0] if kind.startswith("rough") else [None]
    for alpha in alphas:
        p = dict(params) if alpha is None else {**params, "alpha": alpha}
        bsdf = _native.make_bsdf(kind, p)
        for wo in (
            direction(0.0),
            direction(45.0),
            direction(90.0),
            direction(179.0),
            wi[0],
            wi[1],
        ):
            f, pdf = bsdf.eval(wo, wi), bsdf.pdf(wo, wi)
            assert np.isfinite(f).all() and (f >= 0).all(), (alpha, wo)
            assert np.isfinite(pdf).all() and (pdf >= 0).all(), (alpha, wo)
            s_wi, weight, s_pdf, _, valid = bsdf.sample(wo, uniform(5000, seed=9))
            assert np.isfinite(s_wi[valid]).all() and np.isfinite(weight[valid]).all(), (alpha, wo)
            assert (weight[valid] >= 0).all() and (s_pdf[valid] > 0).all(), (alpha, wo)


def test_bad_parameters_are_rejected() -> None:
    with pytest.raises(ValueError, match="'alpha' is 1.5; it must lie in \\[0, 1\\]"):
        _native.make_bsdf("roughplastic", {"alpha": 1.5})
    with pytest.raises(ValueError, match="'distribution' is 'phong'; use one of: beckmann, ggx"):
        _native.make_bsdf("roughconductor", {"distribution": "phong"})
    with pytest.raises(ValueError, match="'material' is 'Gold'; use one of: none, Ag"):
        _native.make_bsdf("conductor", {"material": "Gold"})
    with pytest.raises(ValueError, match="either 'material' or 'eta' and 'k'"):
        _native.make_bsdf("roughconductor", {"material": "Au", "eta": (1, 1, 1)})
    with pytest.raises(ValueError, match="'ior' is 1; it must lie in \\[1.001, 10\\]"):
        _native.make_bsdf("roughdielectric", {"ior": 1.0})
    with pytest.raises(ValueError, match="'specularTransmittance' has component 2"):
        _native.make_bsdf("thindielectric", {"specularTransmittance": (2, 0, 0)})

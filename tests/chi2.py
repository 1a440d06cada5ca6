"""Chi-square goodness-of-fit of a direction sampler against its density, on the sphere.

Directions are binned on a (theta, phi) grid; each cell's expected count is the density integrated
over the cell (midpoint rule on a finer sub-grid, in solid angle). Cells expecting fewer than five
samples are pooled, and the samples the sampler did not return as non-delta directions (delta lobes,
failures) form one more cell whose expectation is the density's missing mass. A wrong pdf, a
mis-normalised lobe or a sampler that disagrees with its pdf all fail this test.
"""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import stats

THETA_CELLS = 24
PHI_CELLS = 48
SUBDIVISIONS = 24
MIN_EXPECTED = 5.0
QUADRATURE_TOLERANCE = 1e-4


@dataclass
class Chi2Result:
    p_value: float
    statistic: float
    dof: int
    pdf_integral: float


def _directions(theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
    s = np.sin(theta)
    return np.stack([s * np.cos(phi), s * np.sin(phi), np.cos(theta)], axis=-1).astype(np.float32)


def _integrate_band(
    pdf: Callable[[np.ndarray], np.ndarray], first: int, cells: int, t_sub: int, phi_sub: int
) -> np.ndarray:
    """Integral of pdf over theta cells [first, first + cells) and every phi cell, with t_sub
    and phi_sub sub-cells per cell."""
    nt, nphi = cells * t_sub, PHI_CELLS * phi_sub
    t0 = first * np.pi / THETA_CELLS + np.arange(nt) * np.pi / (THETA_CELLS * t_sub)
    t1 = t0 + np.pi / (THETA_CELLS * t_sub)
    phi = (np.arange(nphi) + 0.5) * 2 * np.pi / nphi
    tt, pp = np.meshgrid(0.5 * (t0 + t1), phi, indexing="ij")
    values = pdf(_directions(tt.ravel(), pp.ravel())).reshape(nt, nphi).astype(np.float64)
    # Solid angle of a sub-cell: sin(theta) dtheta dphi, exact in theta.
    area = ((np.cos(t0) - np.cos(t1)) * (2 * np.pi / nphi))[:, None]
    sub = values * area
    return sub.reshape(cells, t_sub, PHI_CELLS, phi_sub).sum(axis=(1, 3))


def integrate_cells(
    pdf: Callable[[np.ndarray], np.ndarray],
    subdivisions: int = SUBDIVISIONS,
    horizon_subdivisions: int | None = None,
) -> np.ndarray:
    """Integral of pdf over every (theta, phi) cell, shape (THETA_CELLS, PHI_CELLS).

    horizon_subdivisions: theta sub-cells for the two cells beside the horizon, where the
    densities of rough refraction at grazing angles have steep ridges the default misses."""
    cells = _integrate_band(pdf, 0, THETA_CELLS, subdivisions, subdivisions)
    if horizon_subdivisions is not None:
        h = THETA_CELLS // 2 - 1
        cells[h : h + 2] = _integrate_band(pdf, h, 2, horizon_subdivisions, subdivisions)
    return cells


def histogram(directions: np.ndarray) -> np.ndarray:
    d = directions.astype(np.float64)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    theta = np.arccos(np.clip(d[:, 2], -1, 1))
    phi = np.mod(np.arctan2(d[:, 1], d[:, 0]), 2 * np.pi)
    ti = np.clip((theta / np.pi * THETA_CELLS).astype(int), 0, THETA_CELLS - 1)
    pi = np.clip((phi / (2 * np.pi) * PHI_CELLS).astype(int), 0, PHI_CELLS - 1)
    counts = np.zeros((THETA_CELLS, PHI_CELLS))
    np.add.at(counts, (ti, pi), 1)
    return counts


def chi2_test(
    sampled: np.ndarray,
    total: int,
    pdf: Callable[[np.ndarray], np.ndarray],
    subdivisions: int = SUBDIVISIONS,
    horizon_subdivisions: int | None = None,
) -> Chi2Result:
    """sampled: the non-delta directions returned out of `total` attempts. Densities with sharp
    edges (lights) need more subdivisions for the quadrature to see their corners."""
    integral = integrate_cells(pdf, subdivisions, horizon_subdivisions)
    missing_expected = total * max(0.0, 1.0 - integral.sum())
    missing_observed = total - len(sampled)
    expected, observed = integral.ravel() * total, histogram(sampled).ravel()
    # A missing mass below the quadrature's resolution is not testable; otherwise it is a cell.
    if missing_expected >= MIN_EXPECTED or missing_observed > QUADRATURE_TOLERANCE * total:
        expected = np.append(expected, missing_expected)
        observed = np.append(observed, missing_observed)
    order = np.argsort(expected)
    expected, observed = expected[order], observed[order]
    # Pool the low-expectation cells into one so the chi-square approximation holds.
    low = expected < MIN_EXPECTED
    pooled_e = np.append(expected[~low], expected[low].sum())
    pooled_o = np.append(observed[~low], observed[low].sum())
    keep = pooled_e > 0
    if np.any(pooled_o[~keep] > 0):
        return Chi2Result(0.0, np.inf, 0, float(integral.sum()))
    pooled_e, pooled_o = pooled_e[keep], pooled_o[keep]
    statistic = float(np.sum((pooled_o - pooled_e) ** 2 / pooled_e))
    dof = len(pooled_e) - 1
    return Chi2Result(float(stats.chi2.sf(statistic, dof)), statistic, dof, float(integral.sum()))


def sidak_alpha(alpha: float, tests: int) -> float:
    """Per-test significance keeping the family-wise error at alpha."""
    return 1.0 - (1.0 - alpha) ** (1.0 / tests)


def check_bsdf_sampler(
    bsdf,
    wo: np.ndarray,
    u: np.ndarray,
    significance: float,
    subdivisions: int = SUBDIVISIONS,
    horizon_subdivisions: int | None = None,
) -> None:
    """A BSDF's sample() at wo with random numbers u: the non-delta directions follow pdf()
    (chi-square at the given per-test significance, pdf integrating to at most one), and the
    returned pdf and weight agree with pdf() and eval() / pdf()."""
    wi, weight, pdf, delta, valid = bsdf.sample(wo, u)
    ok = valid & ~delta
    result = chi2_test(
        wi[ok], len(u), lambda d: bsdf.pdf(wo, d), subdivisions, horizon_subdivisions
    )
    assert result.pdf_integral <= 1.0 + 2e-3
    assert result.p_value > significance, result
    sel = np.flatnonzero(ok)[:20000]
    np.testing.assert_allclose(pdf[sel], bsdf.pdf(wo, wi[sel]), rtol=2e-3)
    expected = bsdf.eval(wo, wi[sel]) / pdf[sel][:, None]
    np.testing.assert_allclose(weight[sel], expected, rtol=2e-3, atol=1e-6)


def direction(theta_deg: float, phi: float = 0.3) -> np.ndarray:
    """The unit direction at polar angle theta_deg (> 90: below the surface) and azimuth phi."""
    t = np.radians(theta_deg)
    return np.array([np.sin(t) * np.cos(phi), np.sin(t) * np.sin(phi), np.cos(t)], np.float32)


def uniform(n: int, seed: int) -> np.ndarray:
    """n triples of uniform numbers (a lobe choice and a 2D sample each), fixed by seed."""
    return np.random.default_rng(seed).random((n, 3), dtype=np.float32)


def config_id(c: tuple[str, dict]) -> str:
    """A test id for a (BSDF type, parameters) configuration."""
    return c[0] + "-" + "-".join(f"{k}={v}" for k, v in c[1].items())

"""Comparing integrators statistically: block means of independent renders, z-tests whose
variances come from the spread between renders (so splatted estimates are covered too)."""

from __future__ import annotations

import numpy as np

from fiiray import _native

RES = 24
BLOCK = 4
RUNS = 8


def frame(scene: _native.Scene, integrator: str, spp: int, seed: int, **settings: object) -> dict:
    s = {
        "width": RES,
        "height": RES,
        "max_depth": 5,
        "filter": "box",
        "integrator": integrator,
        **settings,
    }
    return _native.render_chunk(scene, s, (0, 0, RES, RES), (0, spp), seed=seed)


def image(b: dict, spp: int) -> np.ndarray:
    img = b["radiance"] / b["weight"][..., None]
    if "splat" not in b:
        return img
    # Metropolis splats are scaled by the mean brightness of their uniform points.
    total, count = b.get("brightness", (1.0, 1))
    return img + b["splat"] * (total / count) / spp


def blocks(a: np.ndarray) -> np.ndarray:
    k = RES // BLOCK
    return a.reshape(k, BLOCK, k, BLOCK, 3).mean(axis=(1, 3))


def block_estimates(
    scene: _native.Scene, integrator: str, spp: int, seed0: int = 0, **settings: object
) -> tuple[np.ndarray, np.ndarray]:
    """(mean, variance of the mean) of every block over RUNS independent renders."""
    renders = np.stack(
        [
            blocks(image(frame(scene, integrator, spp, seed0 + seed, **settings), spp))
            for seed in range(RUNS)
        ]
    )
    return renders.mean(axis=0), renders.var(axis=0, ddof=1) / RUNS + 1e-12


def frame_estimate(
    scene: _native.Scene, integrator: str, spp: int, seed0: int = 0, **settings: object
) -> tuple[float, float]:
    """(mean, variance of the mean) of the whole frame's average over RUNS renders: for
    estimators too noisy to compare block by block."""
    means = [
        float(image(frame(scene, integrator, spp, seed0 + seed, **settings), spp).mean())
        for seed in range(RUNS)
    ]
    return float(np.mean(means)), float(np.var(means, ddof=1)) / RUNS + 1e-15


def assert_estimates_agree(
    a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray], tolerance: float = 0.02
) -> None:
    z = (a[0] - b[0]) / np.sqrt(a[1] + b[1])
    # z follows roughly Student's t with 7 degrees of freedom: E[z^2] = 1.4. A bias of a few
    # percent in many blocks drives the mean square far higher.
    assert np.mean(z**2) < 2.5, np.mean(z**2)
    ratio = a[0].mean() / b[0].mean()
    assert abs(ratio - 1) < tolerance, ratio


def assert_agree(
    scene: _native.Scene,
    candidate: str = "light",
    spp: int = 64,
    path_spp: int = 32,
    **settings: object,
) -> None:
    """`candidate` and `path` agree block by block."""
    assert_estimates_agree(
        block_estimates(scene, candidate, spp, **settings),
        block_estimates(scene, "path", path_spp, seed0=100, **settings),
    )

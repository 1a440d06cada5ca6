"""Equal-time error of fiiRay against Mitsuba 3 on one scene, each renderer measured against
itself: every configuration renders twice with other seeds and its relMSE is read from the two
renders' difference, so neither renderer's converged image has to be the other's reference
(they may place texel centres differently, filter textures differently) and no reference's own
noise sets a floor. Shared by ``bench.peers.hdri`` and ``bench.peers.textured``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import fiiray
from bench.metrics import EPSILON
from bench.peers.equal_time import THREADS, Curve, render_fiiray, render_mitsuba
from bench.peers.mitsuba_scene import import_mitsuba, to_mitsuba
from bench.report import table
from fiiray.scene_loader import parse_scene

MITSUBA_SAMPLERS = ("independent", "stratified", "multijitter", "ldsampler")
CHECKPOINTS = (5.0, 15.0)


def _error_at(a: Curve, b: Curve, t: float) -> float:
    """relMSE at time t of one render, from two independent ones: their difference has twice
    each one's variance, so no reference (whose own noise would set a floor) is needed. Each
    curve's image at the last pass before t."""
    ia = max(int(np.searchsorted(a.seconds, t, side="right")) - 1, 0)
    ib = max(int(np.searchsorted(b.seconds, t, side="right")) - 1, 0)
    x, y = a.images[ia].astype(np.float64), b.images[ib].astype(np.float64)
    mean = 0.5 * (x + y)
    return float(np.mean((x - y) ** 2 / (mean**2 + EPSILON)) / 2)


def compare(path: Path, title: str, budget: float, width: int, height: int, max_depth: int) -> str:
    """The markdown report of fiiRay `path` (Sobol, independent) against Mitsuba's `path` with
    every sampler it has (its fastest CPU variant, llvm_ad_rgb), on the scene at `path`."""
    mi = import_mitsuba("llvm_ad_rgb")
    description = parse_scene(path)
    size = (width, height)
    scene = fiiray.load_scene(path)
    extra = {"max_depth": max_depth, "integrator": "path"}
    curves: dict[str, tuple[Curve, Curve]] = {}
    for sampler in ("sobol", "independent"):
        settings = {**extra, "sampler": sampler}
        curves[f"fiiRay path ({sampler})"] = (
            render_fiiray(scene, size, settings, budget, seed=7),
            render_fiiray(scene, size, settings, budget, seed=8),
        )
    base = to_mitsuba(mi, description, width=width, height=height, spp=1, max_depth=max_depth)
    for sampler in MITSUBA_SAMPLERS:
        sensor = {**base["sensor"], "sampler": {"type": sampler, "sample_count": 1}}
        scene_dict = {**base, "sensor": sensor}
        curves[f"Mitsuba path ({sampler})"] = (
            render_mitsuba(mi, scene_dict, budget, width * height, first_seed=0),
            render_mitsuba(mi, scene_dict, budget, width * height, first_seed=100_000),
        )
    rows = []
    for name, (a, b) in curves.items():
        speed = 0.5 * (a.samples_per_second + b.samples_per_second) / 1e6
        rows.append([name, speed, *(_error_at(a, b, t) for t in CHECKPOINTS)])
    fi_image = np.mean(
        [c[0].images[-1] for n, c in curves.items() if n.startswith("fiiRay")], axis=0
    )
    mi_image = np.mean(
        [c[0].images[-1] for n, c in curves.items() if n.startswith("Mitsuba")], axis=0
    )
    mitsuba_rows = [r for r in rows if r[0].startswith("Mitsuba")]
    best = [min(r[2 + i] for r in mitsuba_rows) for i in range(len(CHECKPOINTS))]
    ratio_rows = [[r[0], *(r[2 + i] / best[i] for i in range(len(best)))] for r in rows[:2]]
    headers = ["renderer", "Msamples/s", *(f"relMSE at {c:g} s" for c in CHECKPOINTS)]
    return "\n\n".join(
        [
            f"# {title}, fiiRay vs Mitsuba 3 (llvm_ad_rgb), {width}x{height}, "
            f"{THREADS} threads, max depth {max_depth}",
            "relMSE from two independent renders of each configuration (half the mean squared "
            "difference over the squared mean, +0.01), so no reference's noise enters.",
            table(headers, rows),
            "fiiRay's relMSE / the best Mitsuba sampler's at each time:",
            table(["renderer", *(f"at {c:g} s" for c in CHECKPOINTS)], ratio_rows),
            f"Image means, fiiRay / Mitsuba: {float(fi_image.mean()) / float(mi_image.mean()):.4f}",
        ]
    )

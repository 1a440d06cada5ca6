"""(d) Error versus render time of the `simple` and `path` integrators.

Error is the relative MSE against a converged reference: mean over pixels and channels of
(x - ref)^2 / (ref^2 + 0.01), the usual measure that does not let bright pixels dominate.
The reference is rendered once with many samples (with `path`, and a different seed than the
measured runs so its noise is independent) and cached under bench/results/tmp/.
"""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from bench.config import BenchConfig, Section
from bench.metrics import relative_mse
from bench.report import new_figure, save_figure, table

INTEGRATORS = ("simple", "path")
REFERENCE_SEED = 1_000_003


def _scene_path(cfg: BenchConfig) -> Path:
    return cfg.scene or cfg.repo_root / "scenes" / "cornell-box" / "cornell-box.xml"


def reference_image(
    cfg: BenchConfig,
    scene: Any,
    path: Path,
    size: tuple[int, int],
    spp: int,
    integrator: str = "path",
) -> tuple[np.ndarray, float, bool]:
    """(reference image, seconds it took to render, whether it came from the cache)."""
    from fiiray import _native
    from fiiray.imageio import read_image, write_image
    from fiiray.render import render_chunk

    width, height = size
    key = {
        # A rebuilt renderer may render differently: its binary is part of the cache key.
        "native_sha256": hashlib.sha256(Path(_native.__file__).read_bytes()).hexdigest(),
        "scene": str(path.resolve()),
        "scene_sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
        "size": [width, height],
        "spp": spp,
        "seed": REFERENCE_SEED,
        "integrator": integrator,
    }
    digest = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]
    image_path = (
        cfg.tmp_dir / f"reference-{path.stem}-{integrator}-{width}x{height}-{spp}spp-{digest}.exr"
    )
    meta_path = image_path.with_suffix(".json")
    if image_path.is_file() and meta_path.is_file():
        meta = json.loads(meta_path.read_text())
        if meta.get("key") == key:
            return read_image(image_path), float(meta["seconds"]), True
    start = time.perf_counter()
    buffers = render_chunk(
        scene,
        {"width": width, "height": height, "integrator": integrator},
        samples=(0, spp),
        seed=REFERENCE_SEED,
    )
    seconds = time.perf_counter() - start
    image = buffers.image()
    write_image(image_path, image)
    meta_path.write_text(json.dumps({"key": key, "seconds": seconds}, indent=2))
    return image, seconds, False


def error_curve(
    scene: Any,
    integrator: str,
    size: tuple[int, int],
    max_spp: int,
    reference: np.ndarray,
    max_seconds: float = float("inf"),
    **extra: Any,
) -> list[tuple[int, float, float]]:
    """(spp, cumulative seconds, relMSE) after passes of 1, 1, 2, 4, ... samples, until
    max_spp samples or max_seconds of rendering; `extra` are more render settings."""
    from fiiray.render import render_chunk

    width, height = size
    settings = {"width": width, "height": height, "integrator": integrator, **extra}
    points: list[tuple[int, float, float]] = []
    total = None
    done, seconds = 0, 0.0
    while done < max_spp and seconds < max_seconds:
        count = min(max(1, done), max_spp - done)
        start = time.perf_counter()
        chunk = render_chunk(scene, settings, samples=(done, count), seed=7)
        seconds += time.perf_counter() - start
        total = chunk if total is None else total.accumulate(chunk)
        done += count
        points.append((done, seconds, relative_mse(total.image(), reference)))
    return points


def run(cfg: BenchConfig) -> Section:
    title = "(d) Convergence: error vs time"
    path = _scene_path(cfg)
    if not path.is_file():
        return Section(title, "", notes=[f"skipped: scene {path} not found (pass --scene)"])
    from fiiray.scene_loader import load_scene

    scene = load_scene(path)
    size = (32, 32) if cfg.quick else (128, 128)
    ref_spp = 256 if cfg.quick else 8192
    max_spp = 16 if cfg.quick else 1024
    reference, ref_seconds, cached = reference_image(cfg, scene, path, size, ref_spp)
    curves = {name: error_curve(scene, name, size, max_spp, reference) for name in INTEGRATORS}

    rows = []
    for i, (spp, _, _) in enumerate(curves[INTEGRATORS[0]]):
        row: list[object] = [spp]
        for name in INTEGRATORS:
            _, secs, err = curves[name][i]
            row += [secs, f"{err:.3e}"]
        rows.append(row)
    headers = ["spp"] + [f"{n} {q}" for n in INTEGRATORS for q in ("seconds", "relMSE")]
    # Efficiency = 1 / (error x time): higher is better, constant once the error falls as 1/spp.
    eff = {n: 1.0 / (curves[n][-1][1] * curves[n][-1][2]) for n in INTEGRATORS}
    shown = path.relative_to(cfg.repo_root) if path.is_relative_to(cfg.repo_root) else path
    origin = "cached" if cached else f"rendered in {ref_seconds:.1f} s"
    body = [
        f"Scene `{shown}` at {size[0]}x{size[1]}, all cores, seed 7. Reference: `path`, "
        f"{ref_spp} spp ({origin}); its own noise adds about {max_spp / ref_spp:.2g}x the "
        "error of the last measured point. A curve that levels off well above that floor "
        "estimates a different image than the `path` reference (bias).",
        "",
        table(headers, rows),
        "",
        "Efficiency 1/(relMSE x seconds) at the last point: "
        + ", ".join(f"{n} {eff[n]:.3g}" for n in INTEGRATORS)
        + f" (path/simple = {eff['path'] / eff['simple']:.3g}).",
    ]
    return Section(title, "\n".join(body), [_plot(cfg, curves)])


def _plot(cfg: BenchConfig, curves: dict[str, list[tuple[int, float, float]]]) -> Path:
    fig, ax = new_figure(6.5, 4.5)
    for name, points in curves.items():
        t = np.array([p[1] for p in points])
        e = np.array([p[2] for p in points])
        ax.loglog(t, e, "o-", label=name, markersize=3)
    # A 1/t guide through the first path point: unbiased Monte Carlo error falls along it.
    t0, e0 = curves["path"][0][1], curves["path"][0][2]
    t_end = max(p[1] for pts in curves.values() for p in pts)
    ax.loglog([t0, t_end], [e0, e0 * t0 / t_end], "k--", linewidth=0.8, label="slope -1")
    ax.set_xlabel("render time (s)")
    ax.set_ylabel("relative MSE")
    ax.grid(True, which="both", linewidth=0.3)
    ax.legend()
    return save_figure(fig, cfg.results_dir / "convergence.png")

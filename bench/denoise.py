"""(l) Denoising: relMSE of the raw and the denoised image against a converged reference.

Every example scene (but the instancing generator) renders with `path` at 1, 2, 4, ... 16
samples per pixel (passes adding up, seed fixed) with the albedo and normal AOVs, and each
state is denoised by Open Image Denoise; the reference is the scene's `path` render at many
samples with another seed (cached, as part (d) does). relMSE is measured against it, time is
the render's plus, for the denoised image, the denoiser's. The issue's target: denoised relMSE
<= 0.25x the raw image's at low spp. The curves are plotted and tabled per scene. Also the
denoiser's cost per megapixel on this machine, at the final image's quality and the previews'.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from bench.config import BenchConfig, Section
from bench.convergence import reference_image
from bench.metrics import relative_mse
from bench.report import new_figure, save_figure, table
from fiiray import load_scene, render_chunk
from fiiray.denoise import denoise, denoise_buffers, guided

SCENES = (
    "cornell-box",
    "cornell-box-mirror-glass",
    "caustic",
    "indirect-only",
    "veach-mis",
    "depth-of-field",
    "hdri-studio",
    "spot-lights",
    "many-lights",
    "sun-sky",
    "textured",
)
# The spp whose ratio the summary reports (the "low spp").
LOW_SPP = 4


def guided_scene(
    cfg: BenchConfig, name: str, width: int, ref_spp: int
) -> tuple[Any, Any, np.ndarray]:
    """An example scene, its `path` settings at this width with the denoiser's guide AOVs, and
    its reference image (cached)."""
    path: Path = cfg.repo_root / "scenes" / name / f"{name}.xml"
    scene = load_scene(path)
    s = scene.settings
    size = (width, max(1, round(width * s.height / s.width)))
    reference, _, _ = reference_image(cfg, scene, path, size, ref_spp)
    return scene, guided(s.replace(width=size[0], height=size[1], integrator="path")), reference


def _curve(
    scene: object, settings: object, reference: np.ndarray, max_spp: int
) -> list[list[float]]:
    """[spp, seconds, raw relMSE, denoised seconds, denoised relMSE] after each pass."""
    points = []
    total, done, seconds = None, 0, 0.0
    while done < max_spp:
        count = max(1, done)
        started = time.perf_counter()
        chunk = render_chunk(scene, settings, samples=(done, count), seed=7)
        seconds += time.perf_counter() - started
        total = chunk if total is None else total.accumulate(chunk)
        done += count
        started = time.perf_counter()
        denoised = denoise_buffers(total)
        denoise_seconds = time.perf_counter() - started
        points.append(
            [
                done,
                seconds,
                relative_mse(total.image(), reference),
                seconds + denoise_seconds,
                relative_mse(denoised, reference),
            ]
        )
    return points


def _denoise_cost(side: int, quality: str) -> float:
    """Seconds per megapixel to denoise a side x side image with albedo and normal (best of 3)."""
    rng = np.random.default_rng(1)
    color = rng.gamma(2.0, 0.25, (side, side, 3)).astype(np.float32)
    albedo = np.full_like(color, 0.5)
    normal = np.zeros_like(color)
    normal[..., 2] = 1
    denoise(color, albedo, normal, quality=quality)  # the first call loads the model
    best = np.inf
    for _ in range(3):
        started = time.perf_counter()
        denoise(color, albedo, normal, quality=quality)
        best = min(best, time.perf_counter() - started)
    return best / (side * side / 1e6)


def _curve_table(curves: dict[str, list[list[float]]]) -> str:
    levels = [int(p[0]) for p in next(iter(curves.values()))]
    header = ["scene"] + [f"{spp} spp: s, relMSE raw / denoised" for spp in levels]
    rows = [
        [name] + [f"{p[1]:.2f} / {p[3]:.2f} s, {p[2]:.2e} / {p[4]:.2e}" for p in points]
        for name, points in curves.items()
    ]
    return table(header, rows)


def run(cfg: BenchConfig) -> Section:
    title = "(l) Denoising: raw vs Open Image Denoise"
    width = 48 if cfg.quick else 96
    ref_spp = 64 if cfg.quick else 512
    max_spp = 4 if cfg.quick else 16
    rows, curves, notes = [], {}, []
    for name in SCENES:
        scene, settings, reference = guided_scene(cfg, name, width, ref_spp)
        points = _curve(scene, settings, reference, max_spp)
        curves[name] = points
        low = next(p for p in points if p[0] >= LOW_SPP)
        last = points[-1]
        rows.append([name, f"{low[2]:.3e}", f"{low[4]:.3e}", low[4] / low[2], last[4] / last[2]])
    ratios = [r[3] for r in rows]
    met = sum(r <= 0.25 for r in ratios)
    side = 128 if cfg.quick else 512
    cost = _denoise_cost(side, "high")
    fast_cost = _denoise_cost(side, "fast")

    fig, (left, right) = new_figure(11, 4.5, ncols=2)
    for i, (name, points) in enumerate(curves.items()):
        p, colour = np.array(points), f"C{i % 10}"
        left.loglog(p[:, 1], p[:, 2], "--", color=colour, linewidth=0.8)
        left.loglog(p[:, 3], p[:, 4], "-", color=colour, label=name)
        right.loglog(p[:, 0], p[:, 4] / p[:, 2], "o-", color=colour, label=name)
    left.set_xlabel("seconds (dashed: raw, solid: denoised, denoiser time included)")
    left.set_ylabel("relMSE")
    right.set_xlabel("spp")
    right.set_ylabel("denoised relMSE / raw relMSE")
    right.axhline(0.25, color="black", linewidth=0.6)
    right.legend(fontsize=6)
    plot = save_figure(fig, cfg.results_dir / "denoise.png")
    if met < len(rows):
        notes.append(
            f"denoised relMSE <= 0.25x raw at {LOW_SPP} spp on {met} of {len(rows)} scenes"
        )
    markdown = "\n\n".join(
        [
            f"{width} px wide, `path`, the scenes' max depth; reference {ref_spp} spp (seed "
            f"apart); passes of 1, 1, 2, 4, ... up to {max_spp} spp; OIDN's RT filter, HDR, "
            "albedo and normal AOVs prefiltered (cleanAux off).",
            table(
                [
                    "scene",
                    f"raw relMSE at {LOW_SPP} spp",
                    "denoised",
                    f"denoised / raw at {LOW_SPP} spp",
                    f"denoised / raw at {max_spp} spp",
                ],
                rows,
            ),
            f"Denoised / raw at {LOW_SPP} spp: median {np.median(ratios):.3f}, worst "
            f"{max(ratios):.3f}; <= 0.25 on {met} of {len(rows)} scenes. Denoising a "
            f"{side}x{side} image with albedo and normal: {cost:.2f} s per megapixel at "
            f"`high` (final images), {fast_cost:.2f} s at `fast` (farm previews).",
            "Error against time, each pass: seconds (the denoised image's include the "
            "denoiser's) and relMSE, raw / denoised.",
            _curve_table(curves),
        ]
    )
    return Section(title, markdown, plots=[plot], notes=notes)

"""(h) Light transport: error versus time of `path` and `bidir` on scenes that favour each.

Scenes: the Cornell box (direct light dominates: `path` is at home), a caustic (a glass sphere
focusing a small light onto the floor), an indirect-only room (lit through a narrow gap) and
Veach's MIS scene (glossy plates and lights of every size). Error is relative MSE against a
converged `bidir` reference (cached under bench/results/tmp/); equal-time ratios are read off
log-log interpolations of the two curves at the last time both reached.
"""

from __future__ import annotations

import numpy as np

from bench.config import BenchConfig, Section
from bench.convergence import error_curve, reference_image
from bench.report import new_figure, save_figure, table

SCENES = ("cornell-box", "caustic", "indirect-only", "veach-mis")
INTEGRATORS = ("path", "bidir")
# Targets of the light-transport issue: bidir at most half of path's error at equal time on
# these two, and at most twice path's on the Cornell box.
FAVOURING_BIDIR = ("caustic", "indirect-only")


def _error_at(curve: list[tuple[int, float, float]], seconds: float) -> float:
    t = np.log([p[1] for p in curve])
    e = np.log([p[2] for p in curve])
    return float(np.exp(np.interp(np.log(seconds), t, e)))


def run(cfg: BenchConfig) -> Section:
    from fiiray.scene_loader import load_scene

    width = 32 if cfg.quick else 96
    ref_spp = 128 if cfg.quick else 2048
    budget = 1.0 if cfg.quick else 12.0
    rows, plots = [], []
    fig, axes = new_figure(13, 3.6, ncols=len(SCENES))
    for ax, name in zip(axes, SCENES, strict=True):
        path = cfg.repo_root / "scenes" / name / f"{name}.xml"
        scene = load_scene(path)
        s = scene.settings
        size = (width, max(1, round(width * s.height / s.width)))
        reference, ref_seconds, _ = reference_image(cfg, scene, path, size, ref_spp, "bidir")
        curves = {
            i: error_curve(scene, i, size, 1 << 20, reference, max_seconds=budget)
            for i in INTEGRATORS
        }
        common = min(c[-1][1] for c in curves.values())
        errors = {i: _error_at(c, common) for i, c in curves.items()}
        ratio = errors["bidir"] / errors["path"]
        target = "<= 0.5" if name in FAVOURING_BIDIR else ("<= 2" if name == "cornell-box" else "")
        rows.append(
            [
                name,
                f"{size[0]}x{size[1]}",
                common,
                f"{errors['path']:.3e}",
                f"{errors['bidir']:.3e}",
                ratio,
                target,
            ]
        )
        for i, points in curves.items():
            ax.loglog([p[1] for p in points], [p[2] for p in points], "o-", ms=3, label=i)
        ax.set_title(name)
        ax.set_xlabel("seconds")
        ax.grid(True, which="both", linewidth=0.3)
    axes[0].set_ylabel("relative MSE")
    axes[0].legend()
    plots.append(save_figure(fig, cfg.results_dir / "transport.png"))
    markdown = "\n".join(
        [
            f"All cores; up to {budget:g} s per integrator and scene; reference `bidir` at "
            f"{ref_spp} spp (different seed).",
            "",
            table(
                [
                    "scene",
                    "size",
                    "equal time (s)",
                    "path relMSE",
                    "bidir relMSE",
                    "bidir / path",
                    "target",
                ],
                rows,
            ),
        ]
    )
    return Section("(h) Light transport: path vs bidir", markdown, plots)

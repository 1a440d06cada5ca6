"""(h) Light transport: error versus time of `path`, `bidir` and Metropolis (`pssmlt` over
either) on scenes that favour each.

Scenes: the Cornell box (direct light dominates: `path` is at home), a caustic (a glass sphere
focusing a small light onto the floor), an indirect-only room (lit through a narrow gap) and
Veach's MIS scene (glossy plates and lights of every size). Error is relative MSE against a
converged `bidir` reference (cached under bench/results/tmp/); equal-time ratios are read off
log-log interpolations of the curves at the last time all of them reached.
"""

from __future__ import annotations

import numpy as np

from bench.config import BenchConfig, Section
from bench.convergence import error_curve, reference_image
from bench.report import new_figure, save_figure, table

SCENES = ("cornell-box", "caustic", "indirect-only", "veach-mis")
# Curve label -> (integrator, further render settings).
INTEGRATORS: dict[str, tuple[str, dict[str, str]]] = {
    "path": ("path", {}),
    "bidir": ("bidir", {}),
    "pssmlt(path)": ("pssmlt", {"pssmlt_integrator": "path"}),
    "pssmlt(bidir)": ("pssmlt", {"pssmlt_integrator": "bidir"}),
}
# Targets of the light-transport issue: bidir or pssmlt at most half of path's error at equal
# time on these two, and bidir at most twice path's on the Cornell box.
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
            label: error_curve(scene, integrator, size, 1 << 20, reference, budget, **extra)
            for label, (integrator, extra) in INTEGRATORS.items()
        }
        common = min(c[-1][1] for c in curves.values())
        errors = {i: _error_at(c, common) for i, c in curves.items()}
        ratios = [errors[i] / errors["path"] for i in INTEGRATORS if i != "path"]
        # The ratio the target is about: the best method's on the scenes favouring bidir and
        # pssmlt, bidir's elsewhere.
        checked = min(ratios) if name in FAVOURING_BIDIR else ratios[0]
        target = "best <= 0.5" if name in FAVOURING_BIDIR else ""
        target = "bidir <= 2" if name == "cornell-box" else target
        size_text = f"{size[0]}x{size[1]}"
        rows.append([name, size_text, common, f"{errors['path']:.3e}", *ratios, checked, target])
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
                    *(f"{i} / path" for i in INTEGRATORS if i != "path"),
                    "checked ratio",
                    "target",
                ],
                rows,
            ),
        ]
    )
    return Section("(h) Light transport: path, bidir, pssmlt", markdown, plots)

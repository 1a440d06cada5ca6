"""Equal-time error under an HDR environment against Mitsuba 3: ``python -m bench.peers.hdri``.

A diffuse sphere, a mirror sphere and a diffuse floor lit only by the studio map of
scenes/hdri-studio (a warm softbox, a rim light, a sky gradient), rendered by fiiRay `path`
(Sobol and independent samplers) and by Mitsuba 3 `path` with its `envmap` emitter (every
sampler it has), on 2 threads each, one after the other in one run. Each configuration renders
twice with other seeds and its error is read from the two renders' difference: the renderers
place the map's texel centres half a texel apart (bench/peers/mitsuba_scene.py), so neither's
converged image is the other's reference, and a reference of either would need far more samples
than a minute gives for its own noise not to set the error's floor.
Mitsuba runs its fastest CPU variant, `llvm_ad_rgb`, which needs an LLVM it can load:
`apt-get install libllvm19` and `DRJIT_LIBLLVM_PATH` naming the libLLVM.so.19 file.
Writes bench/results/peers-hdri.md.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

import fiiray
from bench.convergence import EPSILON
from bench.peers.equal_time import THREADS, Curve, render_fiiray, render_mitsuba
from bench.peers.mitsuba_scene import import_mitsuba, to_mitsuba
from bench.report import table
from fiiray.scene_loader import parse_scene

ROOT = Path(__file__).resolve().parents[2]
STUDIO = ROOT / "scenes" / "hdri-studio"
MITSUBA_SAMPLERS = ("independent", "stratified", "multijitter", "ldsampler")

SCENE = """<scene version="2">
  <mesh name="floor" path="floor.ply" material="floor"/>
  <mesh name="sphere" path="sphere.ply"/>
  <environment type="image" path="studio.exr"><rotate axis="z" angle="20"/></environment>
  <camera><pos x="0" y="-7" z="2.2"/><lookAt x="0" y="0" z="0.8"/><up x="0" y="0" z="1"/>
    <angle>32</angle></camera>
  <materials>
    <mat type="diffuse" name="floor"><color r="0.45" g="0.45" b="0.45"/></mat>
    <mat type="diffuse" name="clay"><color r="0.7" g="0.35" b="0.2"/></mat>
    <mat type="perfectSpecular" name="chrome"><color r="0.9" g="0.9" b="0.9"/></mat>
  </materials>
  <objects>
    <obj name="floor"><prim name="floor"/></obj>
    <obj name="clay"><translate x="-1.2" y="0" z="0.8"/><scale value="0.8"/>
      <prim name="sphere" material="clay"/></obj>
    <obj name="chrome"><translate x="1.2" y="0" z="0.8"/><scale value="0.8"/>
      <prim name="sphere" material="chrome"/></obj>
  </objects>
</scene>
"""


def _scene_folder(folder: Path) -> Path:
    for name in ("floor.ply", "sphere.ply", "studio.exr"):
        shutil.copyfile(STUDIO / name, folder / name)
    path = folder / "hdri-objects.xml"
    path.write_text(SCENE, encoding="utf-8")
    return path


CHECKPOINTS_HERE = (5.0, 15.0)


def _error_at(a: Curve, b: Curve, t: float) -> float:
    """relMSE at time t of one render, from two independent ones: their difference has twice
    each one's variance, so no reference (whose own noise would set a floor) is needed. Each
    curve's image at the last pass before t."""
    ia = max(int(np.searchsorted(a.seconds, t, side="right")) - 1, 0)
    ib = max(int(np.searchsorted(b.seconds, t, side="right")) - 1, 0)
    x, y = a.images[ia].astype(np.float64), b.images[ib].astype(np.float64)
    mean = 0.5 * (x + y)
    return float(np.mean((x - y) ** 2 / (mean**2 + EPSILON)) / 2)


def run(budget: float, width: int, max_depth: int) -> str:
    mi = import_mitsuba("llvm_ad_rgb")
    with tempfile.TemporaryDirectory(prefix="fiiray-hdri-") as tmp:
        path = _scene_folder(Path(tmp))
        description = parse_scene(path)
        height = width * 5 // 8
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
            rows.append([name, speed, *(_error_at(a, b, t) for t in CHECKPOINTS_HERE)])
        fi_image = np.mean(
            [c[0].images[-1] for n, c in curves.items() if n.startswith("fiiRay")], axis=0
        )
        mi_image = np.mean(
            [c[0].images[-1] for n, c in curves.items() if n.startswith("Mitsuba")], axis=0
        )
    mitsuba_rows = [r for r in rows if r[0].startswith("Mitsuba")]
    best = [min(r[2 + i] for r in mitsuba_rows) for i in range(len(CHECKPOINTS_HERE))]
    ratio_rows = [[r[0], *(r[2 + i] / best[i] for i in range(len(best)))] for r in rows[:2]]
    headers = ["renderer", "Msamples/s", *(f"relMSE at {c:g} s" for c in CHECKPOINTS_HERE)]
    return "\n\n".join(
        [
            f"# HDRI-lit objects, fiiRay vs Mitsuba 3 (llvm_ad_rgb), {width}x{height}, "
            f"{THREADS} threads, max depth {max_depth}",
            "relMSE from two independent renders of each configuration (half the mean squared "
            "difference over the squared mean, +0.01), so no reference's noise enters.",
            table(headers, rows),
            "fiiRay's relMSE / the best Mitsuba sampler's at each time:",
            table(["renderer", *(f"at {c:g} s" for c in CHECKPOINTS_HERE)], ratio_rows),
            f"Image means, fiiRay / Mitsuba: {float(fi_image.mean()) / float(mi_image.mean()):.4f}",
        ]
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.peers.hdri", description=__doc__)
    parser.add_argument(
        "--budget", type=float, default=CHECKPOINTS_HERE[-1], help="seconds per render"
    )
    parser.add_argument("--width", type=int, default=128)
    parser.add_argument("--max-depth", type=int, default=8)
    parser.add_argument("--output", type=Path, default=ROOT / "bench" / "results" / "peers-hdri.md")
    args = parser.parse_args(argv)
    report = run(args.budget, args.width, args.max_depth)
    args.output.write_text(report + "\n", encoding="utf-8")
    print(report)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Equal-time error under an HDR environment against Mitsuba 3: ``python -m bench.peers.hdri``.

A diffuse sphere, a mirror sphere and a diffuse floor lit only by the studio map of
scenes/hdri-studio (a warm softbox, a rim light, a sky gradient), rendered by fiiRay `path`
(Sobol and independent samplers) and by Mitsuba 3 `path` with its `envmap` emitter (every
sampler it has), on 2 threads each, one after the other in one run. Each renderer's error is
measured against its own converged image, as the two renderers place the map's texel centres
half a texel apart (bench/peers/mitsuba_scene.py); the converged images are compared too.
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
from bench.convergence import relative_mse
from bench.peers.equal_time import CHECKPOINTS, THREADS, errors_at, render_fiiray, render_mitsuba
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


def run(budget: float, width: int, reference_spp: int, max_depth: int) -> str:
    mi = import_mitsuba("llvm_ad_rgb")
    with tempfile.TemporaryDirectory(prefix="fiiray-hdri-") as tmp:
        path = _scene_folder(Path(tmp))
        description = parse_scene(path)
        height = width * 5 // 8
        size = (width, height)
        scene = fiiray.load_scene(path)
        extra = {"max_depth": max_depth, "integrator": "path"}
        rows, curves = [], {}
        ref_settings = {"width": width, "height": height, "filter": "box", "threads": 0, **extra}
        fi_ref = fiiray.render_chunk(
            scene, ref_settings, samples=(0, reference_spp), seed=99
        ).image()
        for sampler in ("sobol", "independent"):
            curves[f"fiiRay path ({sampler})"] = (
                render_fiiray(scene, size, {**extra, "sampler": sampler}, budget),
                fi_ref,
            )
        base = to_mitsuba(mi, description, width=width, height=height, spp=1, max_depth=max_depth)
        ref_dict = {
            **base,
            "sensor": {
                **base["sensor"],
                "sampler": {"type": "independent", "sample_count": reference_spp},
            },
        }
        mi_ref = np.array(mi.render(mi.load_dict(ref_dict), seed=12_345), dtype=np.float32)
        for sampler in MITSUBA_SAMPLERS:
            scene_dict = {
                **base,
                "sensor": {**base["sensor"], "sampler": {"type": sampler, "sample_count": 1}},
            }
            curves[f"Mitsuba path ({sampler})"] = (
                render_mitsuba(mi, scene_dict, budget, width * height),
                mi_ref,
            )
        for name, (curve, ref) in curves.items():
            errors = errors_at(curve, ref, relative_mse)
            rows.append([name, curve.samples_per_second / 1e6, *errors])
        best_mitsuba = min(rows[2:], key=lambda r: r[-1])
        ratio_rows = [
            [r[0], *(r[i] / best_mitsuba[i] for i in range(2, 2 + len(CHECKPOINTS)))]
            for r in rows[:2]
        ]
        agreement = float(np.mean(fi_ref)) / float(np.mean(mi_ref))
    headers = ["renderer", "Msamples/s", *(f"relMSE at {c:g} s" for c in CHECKPOINTS)]
    return "\n\n".join(
        [
            f"# HDRI-lit objects, fiiRay vs Mitsuba 3 (llvm_ad_rgb), {width}x{height}, "
            f"{THREADS} threads, max depth {max_depth}, references {reference_spp} spp",
            table(headers, rows),
            f"fiiRay's relMSE / the best Mitsuba sampler's ({best_mitsuba[0]}):",
            table(["renderer", *(f"at {c:g} s" for c in CHECKPOINTS)], ratio_rows),
            f"Converged image means, fiiRay / Mitsuba: {agreement:.4f}",
        ]
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.peers.hdri", description=__doc__)
    parser.add_argument(
        "--budget", type=float, default=CHECKPOINTS[-1], help="seconds per renderer"
    )
    parser.add_argument("--width", type=int, default=128)
    parser.add_argument("--reference-spp", type=int, default=4096)
    parser.add_argument("--max-depth", type=int, default=8)
    parser.add_argument("--output", type=Path, default=ROOT / "bench" / "results" / "peers-hdri.md")
    args = parser.parse_args(argv)
    report = run(args.budget, args.width, args.reference_spp, args.max_depth)
    args.output.write_text(report + "\n", encoding="utf-8")
    print(report)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

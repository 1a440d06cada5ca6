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

from bench.peers.self_referenced import CHECKPOINTS, compare

ROOT = Path(__file__).resolve().parents[2]
STUDIO = ROOT / "scenes" / "hdri-studio"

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


def run(budget: float, width: int, max_depth: int) -> str:
    with tempfile.TemporaryDirectory(prefix="fiiray-hdri-") as tmp:
        path = _scene_folder(Path(tmp))
        return compare(path, "HDRI-lit objects", budget, width, width * 5 // 8, max_depth)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.peers.hdri", description=__doc__)
    parser.add_argument("--budget", type=float, default=CHECKPOINTS[-1], help="seconds per render")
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

"""Equal-time error on a textured scene against Mitsuba 3: ``python -m bench.peers.textured``.

scenes/textured as it is (four image textures, a normal map, rough plastic, a rough gold whose
roughness is a texture, rough glass, under the studio map), except that the gold's energy
compensation is off and every rough material's shadowing is separable, as Mitsuba's: the same
models in both renderers. fiiRay `path`
(Sobol and independent) against Mitsuba 3 `path` with every sampler, on 2 threads each, one
after the other; each configuration measured against its own second render
(bench/peers/self_referenced.py). Mitsuba runs `llvm_ad_rgb` (needs libllvm19 and
`DRJIT_LIBLLVM_PATH`). Writes bench/results/peers-textured.md.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path

from bench.peers.self_referenced import CHECKPOINTS, compare

ROOT = Path(__file__).resolve().parents[2]
TEXTURED = ROOT / "scenes" / "textured"


def _scene_folder(folder: Path) -> Path:
    for file in TEXTURED.iterdir():
        shutil.copyfile(file, folder / file.name)
    path = folder / "textured.xml"
    text = path.read_text(encoding="utf-8")
    gold = '<alpha texture="tiles-roughness"/>'
    text = text.replace(gold, gold + "<energyCompensation>false</energyCompensation>")
    # Mitsuba's masking-shadowing: the separable form, on every rough material.
    text = text.replace(
        "<distribution>ggx</distribution>",
        "<distribution>ggx</distribution><shadowing>separable</shadowing>",
    )
    path.write_text(text, encoding="utf-8")
    return path


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.peers.textured", description=__doc__)
    parser.add_argument("--budget", type=float, default=CHECKPOINTS[-1], help="seconds per render")
    parser.add_argument("--width", type=int, default=128)
    parser.add_argument("--max-depth", type=int, default=8)
    parser.add_argument(
        "--output", type=Path, default=ROOT / "bench" / "results" / "peers-textured.md"
    )
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="fiiray-textured-") as tmp:
        path = _scene_folder(Path(tmp))
        height = args.width * 5 // 8
        report = compare(path, "Textured scene", args.budget, args.width, height, args.max_depth)
    args.output.write_text(report + "\n", encoding="utf-8")
    print(report)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

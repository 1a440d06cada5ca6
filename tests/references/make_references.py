"""Render the Mitsuba 3 references that tests/test_references.py compares fiiRay against.

Run from the repository root with the peers extra installed (``pip install -e '.[peers]'``):

    python -m tests.references.make_references

For each scene it writes ``<scene>.exr`` (the reference image) and ``<scene>-variance.exr``
(the variance of each pixel's mean, from the spread of independent batches), plus
references.json with how they were made. The test needs only these files, not Mitsuba. The
variance is stored because the reference is itself a Monte Carlo estimate: a z-score that left
its noise out would blame fiiRay for it.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Sequence
from pathlib import Path

import fiiray
from bench.peers.agreement import SCENES, render_mitsuba
from bench.peers.mitsuba_scene import DEFAULT_VARIANT, import_mitsuba, to_mitsuba
from fiiray.scene_loader import parse_scene

HERE = Path(__file__).resolve().parent
SIZE = 32
SPP = 65536
BATCHES = 64  # 63 degrees of freedom per pixel variance: ~18% relative error, enough here


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spp", type=int, default=SPP)
    parser.add_argument("--size", type=int, default=SIZE)
    parser.add_argument("--batches", type=int, default=BATCHES)
    args = parser.parse_args(argv)
    mi = import_mitsuba(DEFAULT_VARIANT)
    meta: dict[str, object] = {
        "renderer": f"Mitsuba {mi.__version__} ({DEFAULT_VARIANT})",
        "converter": "bench/peers/mitsuba_scene.py",
        "size": args.size,
        "spp": args.spp,
        "batches": args.batches,
        "filter": "box",
        "sampler": "independent",
        "scenes": {},
    }
    for path in SCENES:
        description = parse_scene(path)
        max_depth = description.settings.max_depth
        scene_dict = to_mitsuba(
            mi, description, width=args.size, height=args.size, spp=args.spp, max_depth=max_depth
        )
        start = time.perf_counter()
        estimate = render_mitsuba(mi, scene_dict, args.spp, args.batches)
        name = path.stem
        fiiray.write_image(HERE / f"{name}.exr", estimate.mean)
        fiiray.write_image(HERE / f"{name}-variance.exr", estimate.var)
        meta["scenes"][name] = {  # type: ignore[index]
            "scene": path.relative_to(path.parents[2]).as_posix(),
            "max_depth": max_depth,
            "seconds": round(time.perf_counter() - start, 1),
        }
        print(f"{name}: {time.perf_counter() - start:.1f} s")
    (HERE / "references.json").write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""(o) Colour: what a view transform costs on a 1920 x 1080 frame, on one core.

fiiray.colour.display (OpenColorIO's CPU processor on float32) for each view, best of the
repeats after one call that builds the processor.
"""

from __future__ import annotations

import time

import numpy as np

from bench.config import BenchConfig, Section
from bench.report import table


def run(cfg: BenchConfig) -> Section:
    from fiiray import colour

    height, width = (270, 480) if cfg.quick else (1080, 1920)
    frame = np.random.default_rng(cfg.seed).random((height, width, 3), dtype=np.float32) * 4
    rows: list[list[object]] = []
    for view in colour.VIEWS:
        colour.display(frame[:1], view)  # builds the processor once
        best = float("inf")
        for _ in range(cfg.repeats):
            start = time.perf_counter()
            colour.display(frame, view)
            best = min(best, time.perf_counter() - start)
        rows.append([view, f"{width} x {height}", best, best / (width * height / 1e6)])
    body = f"A random linear frame (values in [0, 4)), best of {cfg.repeats}.\n\n" + table(
        ["view", "frame", "seconds", "s / Mpixel"], rows
    )
    return Section("(o) Colour: view transforms", body)

"""Progressive rendering: the whole frame in passes of consecutive sample ranges.

Rendering in passes instead of one render_chunk call buys three things: a time budget can be met
(the next pass is sized from the measured cost per sample), a cancelled render still has every
finished pass to show, and progress is known in samples. Because sampling is deterministic per
sample index, passes (0, a), (a, b), ... sum to exactly what one call for all samples gives.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from fiiray import _native
from fiiray.render import ChunkBuffers, render_chunk
from fiiray.settings import RenderSettings

# A pass should not run longer than this: it bounds the work lost on cancel and how far the time
# budget can be overrun, while passes stay long enough that their fixed cost does not matter.
MAX_PASS_SECONDS = 2.0
# Fraction of the remaining time budget the next pass is planned to use; estimates from the
# previous pass are noisy, so leave some slack rather than overrun.
BUDGET_SAFETY = 0.9
# An spp cap for time-budget renders without one: far beyond any real render, and small enough
# that first + count stays well inside the native uint64 sample index.
MAX_SAMPLES = 2**62


@dataclass
class ProgressiveResult:
    buffers: ChunkBuffers | None  # None if not even the first pass finished
    elapsed: float  # seconds
    passes: int
    cancelled: bool  # the caller's token stopped the render (not the time budget)


def plan_next_pass(
    done: int,
    seconds_per_sample: float | None,
    spp_limit: int | None,
    time_left: float | None,
) -> int:
    """Sample count of the next pass, or 0 to stop.

    The first pass is a single sample (fast first image and a cost measurement); later passes at
    most double the total so far, last at most MAX_PASS_SECONDS and fit into the time left.
    """
    limit = MAX_SAMPLES if spp_limit is None else min(spp_limit, MAX_SAMPLES)
    remaining = limit - done
    if remaining <= 0:
        return 0
    if done == 0 or seconds_per_sample is None:
        return 1
    count = min(remaining, done)
    per_sample = max(seconds_per_sample, 1e-9)
    count = min(count, max(1, math.floor(MAX_PASS_SECONDS / per_sample)))
    if time_left is not None:
        fits = math.floor(time_left * BUDGET_SAFETY / per_sample)
        if fits < 1:
            return 0
        count = min(count, fits)
    return count


def render_progressive(
    scene: Any,
    settings: RenderSettings,
    *,
    spp: int | None,
    time_budget: float | None = None,
    threads: int | None = None,
    seed: int | None = None,
    cancel: _native.CancelToken | None = None,
    on_progress: Callable[[float, float], None] | None = None,
) -> ProgressiveResult:
    """Render passes until `spp` samples are done or `time_budget` seconds are spent.

    At least one of spp and time_budget must be given. on_progress(samples_done, elapsed) is
    called about every 100 ms with a fractional sample count. The first pass always completes
    (a budget shorter than one sample still yields a one-sample image); a later pass that runs
    past the budget by more than a grace period is cancelled and dropped.
    """
    if spp is None and time_budget is None:
        raise ValueError("give spp, time_budget or both")
    if spp is not None and spp < 1:
        raise ValueError(f"spp must be >= 1, got {spp}")
    if time_budget is not None and not time_budget > 0:
        raise ValueError(f"time budget must be > 0 seconds, got {time_budget}")
    token = cancel if cancel is not None else _native.CancelToken()
    start = time.perf_counter()
    deadline = None if time_budget is None else start + time_budget
    grace = 0.0 if time_budget is None else 0.1 * time_budget + 0.25
    total: ChunkBuffers | None = None
    done = 0
    passes = 0
    seconds_per_sample: float | None = None

    while not token.cancelled:
        now = time.perf_counter()
        time_left = None if deadline is None else deadline - now
        count = plan_next_pass(done, seconds_per_sample, spp, time_left)
        if count == 0:
            break
        first_pass = total is None

        def progress(
            fraction: float, first: int = done, n: int = count, keep: bool = first_pass
        ) -> bool:
            t = time.perf_counter()
            if on_progress is not None:
                on_progress(first + fraction * n, t - start)
            if token.cancelled:
                return False
            # Never drop the first pass: without it there is no image at all.
            return keep or deadline is None or t <= deadline + grace

        pass_start = time.perf_counter()
        try:
            chunk = render_chunk(
                scene,
                settings,
                samples=(done, count),
                seed=seed,
                threads=threads,
                cancel=token,
                progress=progress,
            )
        except _native.RenderCancelled:
            break
        seconds_per_sample = (time.perf_counter() - pass_start) / count
        total = chunk if total is None else total.accumulate(chunk)
        done += count
        passes += 1
        if on_progress is not None:
            on_progress(float(done), time.perf_counter() - start)

    return ProgressiveResult(
        buffers=total,
        elapsed=time.perf_counter() - start,
        passes=passes,
        cancelled=token.cancelled,
    )

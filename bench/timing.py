"""Wall-clock timing with CPU utilisation, so a "1 thread" number that secretly used two cores
is visible in the results rather than hidden in them."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

T = TypeVar("T")


@dataclass(frozen=True)
class Timing:
    seconds: float  # best wall time over the repeats
    cpu_utilisation: float  # process CPU time / wall time of that best run (1.0 = one core busy)


def timed(fn: Callable[[], T]) -> tuple[T, Timing]:
    cpu0, wall0 = time.process_time(), time.perf_counter()
    result = fn()
    wall = time.perf_counter() - wall0
    cpu = time.process_time() - cpu0
    return result, Timing(wall, cpu / wall if wall > 0 else float("nan"))


def best_of(repeats: int, fn: Callable[[], T], warmup: bool = False) -> tuple[T, Timing]:
    """Run `fn` `repeats` times; return the last result and the fastest run's timing.

    warmup: one untimed run first, so page faults on fresh output buffers, thread start-up and
    cold caches are not timed (matters when repeats is 1).
    """
    if warmup:
        fn()
    best: Timing | None = None
    result: T
    for _ in range(max(1, repeats)):
        result, t = timed(fn)
        if best is None or t.seconds < best.seconds:
            best = t
    assert best is not None
    return result, best

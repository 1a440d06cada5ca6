"""stop.denoised_change: a job ends once its denoised image stops changing between rounds.

Measured on the denoiser thread's previews, never on the merge path. For each denoising job it
keeps one denoised preview and the sample level it was made at (the smallest per-pixel sample
count of its image). A later preview whose level is at least twice the kept one's is compared
with it and then kept in its place:

    change = mean over pixels and channels of (new - kept)^2 / (kept^2 + 0.01)

the relMSE of the new image against the kept one (bench/metrics.py's measure). Comparing only
across a doubling of every pixel's samples keeps the rule blind to the order of tiles (in tiles
mode consecutive previews differ by one tile) and to how often the denoiser ran. The farm
reports the latest change of every denoising job, and ends a job with the rule once a change
is below its threshold (strictly: a threshold of 0 never ends one); chunks already out finish
and merge, as with a time limit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

EPSILON = 0.01
# Levels grow by at least this factor between two compared previews.
LEVEL_STEP = 2


def relative_change(new: np.ndarray, kept: np.ndarray) -> float:
    """relMSE of `new` against `kept` (both (H, W, 3) linear)."""
    a, b = new.astype(np.float64), kept.astype(np.float64)
    return float(np.mean((a - b) ** 2 / (b * b + EPSILON)))


@dataclass(frozen=True)
class _Kept:
    level: int
    image: np.ndarray


class DenoisedChanges:
    """The kept preview of each job; used from the denoiser's thread only."""

    def __init__(self) -> None:
        self._kept: dict[str, _Kept] = {}

    def observe(self, job_id: str, level: int, image: np.ndarray) -> float | None:
        """The change this preview makes against the kept one, or None when it is not compared
        (no pixel may be unsampled, and the level must have grown by LEVEL_STEP)."""
        if level < 1:
            return None
        kept = self._kept.get(job_id)
        if kept is not None and level < LEVEL_STEP * kept.level:
            return None
        self._kept[job_id] = _Kept(level, image)
        return None if kept is None else relative_change(image, kept.image)

    def forget(self, job_id: str) -> None:
        self._kept.pop(job_id, None)

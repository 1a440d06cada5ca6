"""Fireflies: pixels whose estimate rests on one or two of their samples.

From the sums every render keeps per pixel (radiance S = sum of the samples, signed by the
filter, and radiance_sq Q = sum of their squares), each channel's effective sample count is

    n_eff = S^2 / Q

(Kish's effective sample size): n for n equal samples, 1 when one sample carries everything,
and for any samples between 1 and n. A pixel's effective count is its smallest over the
channels that received light. A pixel is a firefly when

- it has at least MIN_SAMPLES samples (below that few samples is the normal state),
- its effective count is at most MAX_EFFECTIVE_SAMPLES, and
- its dominant contribution, Q / S (the contribution-weighted mean sample: the spike's own
  value when one sample dominates), is brighter than the frame's mean pixel value (channel
  mean), so a dark pixel that caught one faint path is not counted.

With filters that have negative lobes (Mitchell) S is a signed sum and n_eff only a bound from
below. Light tracing's splats carry no per-sample squares, so they are not judged.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

MIN_SAMPLES = 16
MAX_EFFECTIVE_SAMPLES = 2.0
# Positions listed in a report, brightest spikes first.
WORST_SHOWN = 5


@dataclass(frozen=True)
class Firefly:
    x: int
    y: int  # row from the top
    effective_samples: float
    spike: float  # the dominant contribution Q / S of its worst channel


@dataclass(frozen=True)
class FireflyReport:
    pixels: int  # how many pixels are fireflies
    judged: int  # pixels with at least MIN_SAMPLES samples
    worst: tuple[Firefly, ...]

    def as_dict(self) -> dict[str, object]:
        return {
            "pixels": self.pixels,
            "judged": self.judged,
            "worst": [
                {
                    "x": f.x,
                    "y": f.y,
                    "effective_samples": f.effective_samples,
                    "spike": f.spike,
                }
                for f in self.worst
            ],
        }

    def metadata(self) -> dict[str, str]:
        """EXR header attributes: the count, and the whole report as JSON."""
        return {
            "fiiray:fireflies": str(self.pixels),
            "fiiray:firefly_report": json.dumps(self.as_dict()),
        }

    def summary(self) -> str:
        """One line for a terminal or a viewer: the count and the brightest positions."""
        text = f"{self.pixels} firefly pixels of {self.judged} judged"
        if self.worst:
            text += " (brightest at " + ", ".join(f"{f.x},{f.y}" for f in self.worst) + ")"
        return text


def find_fireflies(
    radiance: np.ndarray, radiance_sq: np.ndarray, samples: np.ndarray | int
) -> FireflyReport:
    """The fireflies of a frame's sums: radiance and radiance_sq (H, W, 3), samples per pixel
    (H, W) or one count for every pixel. Positions are in the arrays' own pixels."""
    s = np.abs(np.asarray(radiance, dtype=np.float64))
    q = np.asarray(radiance_sq, dtype=np.float64)
    n = np.broadcast_to(np.asarray(samples, dtype=np.int64), s.shape[:2])
    sampled = n > 0
    frame_mean = float((s.sum(axis=2)[sampled] / n[sampled]).mean()) / 3 if sampled.any() else 0.0
    judged = n >= MIN_SAMPLES
    # n_eff = S^2/Q <= k and Q/S > the mean, without dividing (Q > 0 follows from the second).
    flagged = (s * s <= MAX_EFFECTIVE_SAMPLES * q) & (q > frame_mean * s) & judged[..., None]
    ys, xs = np.nonzero(flagged.any(axis=2))
    s_f, q_f, hit = s[ys, xs], q[ys, xs], flagged[ys, xs]
    with np.errstate(invalid="ignore", divide="ignore"):
        effective = np.where(q_f > 0.0, s_f * s_f / q_f, np.inf).min(axis=1)
        worst_spike = np.where(hit, q_f / s_f, 0.0).max(axis=1)
    order = np.argsort(-worst_spike, kind="stable")[:WORST_SHOWN]
    worst = tuple(
        Firefly(int(xs[i]), int(ys[i]), float(effective[i]), float(worst_spike[i])) for i in order
    )
    return FireflyReport(len(ys), int(judged.sum()), worst)

"""(n) The converged-when-denoised stop rule (stop.denoised_change) against the raw error stop
(stop.target_error): where each stops, and how far the image it stops with is from converged.

A job as the farm renders it in tiles, with the farm's own code: rounds of 16 spp over the
whole frame (one 64 px tile at this size) merged by the farm's JobImage; after each round the
raw error estimate the target-error rule reads (JobImage.region_errors), and the round's
denoised preview (OIDN at the previews' quality, guided by albedo and normal) fed to the
denoised-change measure (service/denoise_stop.py) as the denoiser thread feeds it. Seconds are
the render's (the farm denoises on its own thread, beside the render). relMSE against the
scene's `path` render at many samples with another seed.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from bench.config import BenchConfig, Section
from bench.denoise import guided_scene
from bench.metrics import relative_mse
from bench.report import table
from fiiray import render_chunk
from fiiray.denoise import denoise
from fiiray.service.denoise_stop import DenoisedChanges
from fiiray.service.denoiser import PREVIEW_QUALITY
from fiiray.service.merger import JobImage

SCENES = ("cornell-box", "cornell-box-mirror-glass", "veach-mis", "textured")
ROUND_SPP = 16  # the farm's samples per tile chunk
DENOISED_CHANGES = (0.01, 0.001)
TARGET_ERRORS = (0.2, 0.1, 0.05)


Round = dict[str, Any]


def _rounds(scene: Any, settings: Any, max_spp: int) -> list[Round]:
    """After each round: spp, render seconds so far, raw error estimate, raw and denoised
    images and the denoised change (None where not compared)."""
    image = JobImage(settings.width, settings.height, False, settings.aovs)
    changes = DenoisedChanges()
    out: list[Round] = []
    seconds = 0.0
    for rnd in range(max_spp // ROUND_SPP):
        started = time.perf_counter()
        chunk = render_chunk(scene, settings, samples=(rnd * ROUND_SPP, ROUND_SPP), seed=7)
        seconds += time.perf_counter() - started
        image.add(f"job.{rnd}.0", chunk)
        raw = image.image()
        denoised = denoise(
            raw, image.aov_image("albedo"), image.aov_image("normal"), quality=PREVIEW_QUALITY
        )
        level = int(image.samples.min())
        out.append(
            {
                "spp": level,
                "seconds": seconds,
                "error": image.relative_error(),
                "raw": raw,
                "denoised": denoised,
                "change": changes.observe("job", level, denoised),
            }
        )
    return out


def _first(rounds: list[Round], reached: Callable[[Round], bool]) -> Round | None:
    return next((r for r in rounds if reached(r)), None)


def run(cfg: BenchConfig) -> Section:
    title = "(n) Denoised-change stop vs the raw error stop"
    width = 32 if cfg.quick else 64
    ref_spp = 256 if cfg.quick else 4096
    max_spp = 64 if cfg.quick else 1024
    rows = []
    for name in SCENES:
        scene, settings, reference = guided_scene(cfg, name, width, ref_spp)
        rounds = _rounds(scene, settings, max_spp)
        rules: list[tuple[str, Callable[[Round], bool]]] = [
            (f"denoised_change {t:g}", lambda r, t=t: r["change"] is not None and r["change"] < t)
            for t in DENOISED_CHANGES
        ] + [
            (f"target_error {t:g}", lambda r, t=t: r["error"] is not None and r["error"] <= t)
            for t in TARGET_ERRORS
        ]
        for rule, reached in rules:
            at = _first(rounds, reached)
            if at is None:
                rows.append([name, rule, f"not by {max_spp}", "", "", ""])
                continue
            rows.append(
                [
                    name,
                    rule,
                    at["spp"],
                    f"{at['seconds']:.2f}",
                    f"{relative_mse(at['raw'], reference):.2e}",
                    f"{relative_mse(at['denoised'], reference):.2e}",
                ]
            )
    markdown = "\n\n".join(
        [
            f"{width} px wide, `path`, rounds of {ROUND_SPP} spp up to {max_spp}; reference "
            f"{ref_spp} spp (another seed). denoised_change: relMSE of a denoised preview "
            "against the one at half its samples per pixel, the job ends below the threshold; "
            "target_error: the farm's raw error estimate (RMS standard error / mean) at or "
            "below it. Both relMSE columns are at the round where the rule stops.",
            table(
                [
                    "scene",
                    "stop rule",
                    "stops at spp",
                    "render s",
                    "raw relMSE",
                    "denoised relMSE",
                ],
                rows,
            ),
        ]
    )
    return Section(title, markdown)

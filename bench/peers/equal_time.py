"""Equal-time error against Mitsuba 3 and LuxCore: ``python -m bench.peers.equal_time``.

Every scene in scenes/ that all three renderers express exactly (see the converters) is
rendered by each renderer and integrator on 2 threads, side by side in one run, and the error
of its image against a converged reference is read after 5, 15 and 60 seconds (scene loading
and acceleration-structure builds excluded, for every renderer alike): relative MSE and FLIP
(HDR-FLIP, the `flip-evaluator` package). Writes bench/results/peers.md and
peers-equal-time.png.

Conventions, so that every renderer estimates the same image: box pixel filter (LuxCore's
NONE), independent random sampling (fiiRay's and Mitsuba's `independent`, LuxCore's RANDOM),
paths up to 64 segments for everyone (LuxCore counts depth differently on specular chains, so
a depth where truncation matters would not mean the same path set; at 64 none of these scenes
has light left to lose), Russian roulette from depth 3. LuxCore's picture sits one row lower,
so images are compared without their bottom row (see luxcore_render). The reference is
fiiRay's `bidir` at many samples (another seed than the runs');
bench/results/peers-agreement.md shows the renderers agree on the converged images.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import fiiray
from bench.metrics import relative_mse
from bench.peers.luxcore_render import render_in_subprocess
from bench.peers.luxcore_scene import write_luxcore_scene
from bench.peers.mitsuba_scene import UnsupportedFeature, import_mitsuba, to_mitsuba
from bench.report import new_figure, save_figure, table
from fiiray.scene_loader import parse_scene

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "bench" / "results"
CHECKPOINTS = (5.0, 15.0, 60.0)
MAX_DEPTH = 64
THREADS = 2
WIDTH = 128
REFERENCE_SPP = 4096
REFERENCE_SEED = 2_000_003
# fiiRay passes last at most this long, so the error is known at many times.
MAX_PASS_SECONDS = 1.0
# LuxCore's film is read at these times (seconds), besides the checkpoints.
LUXCORE_SNAPSHOTS = (0.5, 1.0, 2.0, 3.0, 5.0, 8.0, 15.0, 25.0, 40.0, 60.0)
# Curve label -> fiiRay settings.
FIIRAY_CURVES: dict[str, dict[str, str]] = {
    "fiiRay path": {"integrator": "path"},
    "fiiRay bidir": {"integrator": "bidir"},
    "fiiRay pssmlt": {"integrator": "pssmlt", "pssmlt_integrator": "bidir"},
}
LUXCORE_CURVES = {"LuxCore PATHCPU": "PATHCPU", "LuxCore BIDIRCPU": "BIDIRCPU"}


@dataclass
class Curve:
    """Images of one renderer after growing times, and what they cost."""

    seconds: list[float]
    images: list[np.ndarray]
    samples_per_second: float  # pixel samples (paths started at the camera) per second


def _fiiray_settings(size: tuple[int, int]) -> dict[str, Any]:
    return {
        "width": size[0],
        "height": size[1],
        "filter": "box",
        "sampler": "independent",
        "max_depth": MAX_DEPTH,
        "threads": THREADS,
    }


def _next_pass(done: int, count: int, pass_seconds: float, time_left: float) -> int:
    """Samples of the next pass: double, but at most MAX_PASS_SECONDS and not far past the
    budget."""
    per_sample = pass_seconds / count
    return max(1, min(done, int(min(MAX_PASS_SECONDS, time_left + 0.05) / per_sample)))


def render_fiiray(
    scene: fiiray.Scene, size: tuple[int, int], extra: dict[str, str], budget: float, seed: int = 7
) -> Curve:
    settings = {**_fiiray_settings(size), **extra}
    seconds: list[float] = []
    images: list[np.ndarray] = []
    total = None
    done, elapsed, count = 0, 0.0, 1
    while elapsed < budget:
        start = time.perf_counter()
        chunk = fiiray.render_chunk(scene, settings, samples=(done, count), seed=seed)
        pass_seconds = time.perf_counter() - start
        elapsed += pass_seconds
        total = chunk if total is None else total.accumulate(chunk)
        done += count
        seconds.append(elapsed)
        images.append(total.image())
        count = _next_pass(done, count, pass_seconds, budget - elapsed)
    return Curve(seconds, images, done * size[0] * size[1] / elapsed)


def render_mitsuba(
    mi: Any, scene_dict: dict[str, Any], budget: float, pixels: int, first_seed: int = 0
) -> Curve:
    scene = mi.load_dict(scene_dict)
    mi.render(scene, spp=1, seed=10_000)  # compiles and warms up outside the clock
    seconds: list[float] = []
    images: list[np.ndarray] = []
    total = np.zeros(0)
    done, elapsed, count, batch = 0, 0.0, 1, 0
    while elapsed < budget:
        start = time.perf_counter()
        image = np.array(mi.render(scene, spp=count, seed=first_seed + batch), dtype=np.float64)
        pass_seconds = time.perf_counter() - start
        elapsed += pass_seconds
        total = image * count if done == 0 else total + image * count
        done += count
        batch += 1
        seconds.append(elapsed)
        images.append((total / done).astype(np.float32))
        count = _next_pass(done, count, pass_seconds, budget - elapsed)
    return Curve(seconds, images, done * pixels / elapsed)


def render_luxcore(config: Path, budget: float, pixels: int) -> Curve:
    times = [t for t in LUXCORE_SNAPSHOTS if t <= budget]
    data = render_in_subprocess(config, "--snapshots", ",".join(f"{t:g}" for t in times))
    images = [np.asarray(i, dtype=np.float32) for i in data["images"]]
    seconds = [float(s) for s in data["seconds"]]
    return Curve(seconds, images, int(data["samples"][-1]) * pixels / seconds[-1])


def reference(scene: fiiray.Scene, path: Path, size: tuple[int, int], spp: int) -> np.ndarray:
    """fiiRay bidir at `spp`, cached under bench/results/tmp/ by renderer and scene."""
    from fiiray import _native
    from fiiray.imageio import read_image, write_image

    key = {
        "native_sha256": hashlib.sha256(Path(_native.__file__).read_bytes()).hexdigest(),
        "scene_sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
        "size": list(size),
        "spp": spp,
        "settings": _fiiray_settings(size),
    }
    digest = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]
    cache = RESULTS / "tmp" / f"peers-reference-{path.stem}-{digest}.exr"
    if cache.is_file():
        return read_image(cache)
    settings = {**_fiiray_settings(size), "integrator": "bidir", "threads": 0}
    image = fiiray.render_chunk(scene, settings, samples=(0, spp), seed=REFERENCE_SEED).image()
    cache.parent.mkdir(parents=True, exist_ok=True)
    write_image(cache, image)
    return image


def flip(image: np.ndarray, ref: np.ndarray) -> float:
    import flip_evaluator

    _, mean, _ = flip_evaluator.evaluate(
        np.ascontiguousarray(ref, dtype=np.float32),
        np.ascontiguousarray(np.maximum(image, 0), dtype=np.float32),
        "HDR",
    )
    return float(mean)


def errors_at(curve: Curve, ref: np.ndarray, metric: Callable[..., float]) -> list[float]:
    """The metric at each checkpoint, interpolated log-log between the two measured images
    around it (the last image where a run ended a little short of a checkpoint). Images are
    compared on the rows every renderer returns (LuxCore's lack the bottom one)."""
    rows = ref.shape[0] - 1
    cache: dict[int, float] = {}

    def value(i: int) -> float:
        if i not in cache:
            cache[i] = max(metric(curve.images[i][:rows], ref[:rows]), 1e-30)
        return cache[i]

    out = []
    for c in CHECKPOINTS:
        after = min(int(np.searchsorted(curve.seconds, c)), len(curve.seconds) - 1)
        before = max(after - 1, 0)
        t0, t1 = np.log(curve.seconds[before]), np.log(curve.seconds[after])
        e0, e1 = np.log(value(before)), np.log(value(after))
        w = 0.0 if t1 == t0 else float(np.clip((np.log(c) - t0) / (t1 - t0), 0.0, 1.0))
        out.append(float(np.exp(e0 + w * (e1 - e0))))
    return out


def shared_scenes() -> list[tuple[Path, str | None]]:
    """Every example scene with why it is left out (None: all three renderers express it)."""
    mi = import_mitsuba()
    out = []
    for path in sorted(ROOT.glob("scenes/*/*.xml")):
        description = parse_scene(path)
        try:
            to_mitsuba(mi, description, width=8, height=8, spp=1, max_depth=MAX_DEPTH)
            with tempfile.TemporaryDirectory() as tmp:
                write_luxcore_scene(description, Path(tmp), width=8, height=8, max_depth=MAX_DEPTH)
            out.append((path, None))
        except UnsupportedFeature as e:
            out.append((path, str(e)))
    return out


def run(budget: float, width: int, reference_spp: int, plot: Path, only: Sequence[str] = ()) -> str:
    mi = import_mitsuba()
    import drjit

    drjit.set_thread_count(THREADS)
    scenes = [(p, why) for p, why in shared_scenes() if not only or p.stem in only]
    used = [p for p, why in scenes if why is None]
    rows_error, rows_rate, rows_target, notes = [], [], [], []
    fig, axes = new_figure(4.2 * len(used), 3.8, ncols=len(used))
    axes = np.atleast_1d(axes)
    for ax, path in zip(axes, used, strict=True):
        name = path.stem
        description = parse_scene(path)
        scene = fiiray.load_scene(path)
        s = scene.settings
        size = (width, max(1, round(width * s.height / s.width)))
        pixels = size[0] * size[1]
        ref = reference(scene, path, size, reference_spp)
        curves: dict[str, Curve] = {}
        for label, extra in FIIRAY_CURVES.items():
            curves[label] = render_fiiray(scene, size, extra, budget)
        scene_dict = to_mitsuba(
            mi, description, width=size[0], height=size[1], spp=1, max_depth=MAX_DEPTH
        )
        curves["Mitsuba 3 path"] = render_mitsuba(mi, scene_dict, budget, pixels)
        with tempfile.TemporaryDirectory() as tmp:
            for label, engine in LUXCORE_CURVES.items():
                config = write_luxcore_scene(
                    description,
                    Path(tmp) / engine,
                    width=size[0],
                    height=size[1],
                    max_depth=MAX_DEPTH,
                    engine=engine,
                    threads=THREADS,
                )
                curves[label] = render_luxcore(config, budget, pixels)
        rel = {label: errors_at(c, ref, relative_mse) for label, c in curves.items()}
        flips = {label: errors_at(c, ref, flip) for label, c in curves.items()}
        for label, c in curves.items():
            rows_error.append(
                [name, label]
                + [f"{v:.3e}" for v in rel[label]]
                + [f"{v:.4f}" for v in flips[label]]
            )
            rows_rate.append([name, label, c.samples_per_second / 1e6])
            rows = ref.shape[0] - 1
            errors = [relative_mse(i[:rows], ref[:rows]) for i in c.images]
            ax.loglog(c.seconds, errors, "-", label=label)
        best = {
            t: min((rel[label][k], label) for label in FIIRAY_CURVES)
            for k, t in enumerate(CHECKPOINTS)
        }
        target = 0.5 if name == "caustic" else 1.0
        for k, t in enumerate(CHECKPOINTS):
            ratio = best[t][0] / rel["Mitsuba 3 path"][k]
            flip_best = min(flips[label][k] for label in FIIRAY_CURVES)
            flip_ratio = flip_best / flips["Mitsuba 3 path"][k]
            verdict = "yes" if ratio <= target else "**no**"
            rows_target.append(
                [name, f"{t:g}", best[t][1], ratio, flip_ratio, f"<= {target:g}", verdict]
            )
        ax.set_title(f"{name} ({size[0]}x{size[1]})")
        ax.set_xlabel("seconds")
        ax.grid(True, which="both", linewidth=0.3)
    axes[0].set_ylabel("relative MSE")
    axes[0].legend(fontsize=7)
    save_figure(fig, plot)
    for path, why in scenes:
        if why is not None:
            notes.append(f"- `{path.relative_to(ROOT)}` is left out: {why}.")
    lines = [
        "# fiiRay against Mitsuba 3 and LuxCore at equal time",
        "",
        f"Generated {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} by "
        f"`python -m bench.peers.equal_time` ({THREADS} threads each, one renderer at a time, "
        f"side by side in one run), {width} pixels wide, up to {budget:g} s each; reference "
        f"fiiRay `bidir` at {reference_spp} spp. Mitsuba {mi.__version__} (scalar_rgb).",
        "",
        (__doc__ or "").split("\n\n", 1)[1].strip(),
        "",
        "## Equal-time error ratios",
        "",
        "Best fiiRay integrator's relative MSE over Mitsuba's at each time (target: at most 1, "
        "at most 0.5 on the caustic scene); the FLIP ratio alongside.",
        "",
        table(
            ["scene", "seconds", "best fiiRay", "relMSE ratio", "FLIP ratio", "target", "met"],
            rows_target,
        ),
        "",
        "## Errors",
        "",
        table(
            ["scene", "renderer"]
            + [f"relMSE {t:g} s" for t in CHECKPOINTS]
            + [f"FLIP {t:g} s" for t in CHECKPOINTS],
            rows_error,
        ),
        "",
        "## Samples per second",
        "",
        "Camera paths started per second, in millions (over the whole run).",
        "",
        table(["scene", "renderer", "Msamples/s"], rows_rate),
        "",
        f"![error versus time]({plot.name})",
        "",
        "- LuxCore's BIDIRCPU converges to an image 3–7% brighter than every other estimator "
        "here, LuxCore's own PATHCPU included, on the same scene files "
        "(peers-agreement.md), so its error levels off at that bias.",
        *notes,
    ]
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument(
        "--budget", type=float, default=CHECKPOINTS[-1], help="seconds per renderer and scene"
    )
    parser.add_argument("--width", type=int, default=WIDTH, help="image width in pixels")
    parser.add_argument("--reference-spp", type=int, default=REFERENCE_SPP)
    parser.add_argument(
        "--scenes", default="", help="comma-separated scene names (default: every shared one)"
    )
    parser.add_argument("--out", type=Path, default=RESULTS / "peers.md")
    args = parser.parse_args(argv)
    only = [n.strip() for n in args.scenes.split(",") if n.strip()]
    plot = args.out.with_name(f"{args.out.stem}-equal-time.png")
    report = run(args.budget, args.width, args.reference_spp, plot, only)
    args.out.write_text(report)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Do fiiRay, Mitsuba 3 and LuxCore render the same images? ``python -m bench.peers.agreement``.

Renders the two Cornell boxes with fiiRay and each peer (box filter, independent sampler, the
same max_depth, a small image at many samples) and writes bench/results/peers-agreement.md with
per-channel image means, relative MSE and side-by-side PNGs. LuxCore runs at max_depth 64 (its
depth limits count specular chains differently, so only a depth where truncation loses nothing
means the same paths), with its PATHCPU and BIDIRCPU engines.

Noise is measured, not guessed, so that "agree" has a meaning: fiiRay's variance of each
pixel's mean comes from its radiance_sq sums; the peers render in independent batches (different
seeds) and the spread of the batch means gives their variance. The image mean's standard error
follows from the per-pixel variances (pixels are independent with an independent sampler), so
every difference is also given in standard errors (z).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import fiiray
from bench.peers.luxcore_render import render_in_subprocess
from bench.peers.luxcore_scene import ENGINES, write_luxcore_scene
from bench.peers.mitsuba_scene import DEFAULT_VARIANT, import_mitsuba, to_mitsuba
from fiiray.scene_loader import parse_scene

ROOT = Path(__file__).resolve().parents[2]
SCENES = (
    ROOT / "scenes/cornell-box/cornell-box.xml",
    ROOT / "scenes/cornell-box-mirror-glass/cornell-box-mirror-glass.xml",
)
RESULTS = ROOT / "bench/results"
CHANNELS = ("R", "G", "B")
# relMSE = mean((a - b)^2 / (b^2 + eps)); eps keeps black pixels from dominating (as in the
# denoising literature, which uses 1e-2 for images of this brightness).
REL_MSE_EPS = 1e-2
# Both renderers store float32: pixels without noise (the light seen directly) still differ by
# an ulp or two (~2e-7 relative), which a zero variance would turn into a huge z. This floor on
# a pixel's standard deviation, relative to its value, is well above float32 rounding and far
# below any noise that matters.
ROUNDING_FLOOR = 1e-6


@dataclass
class Estimate:
    """A rendered image (H, W, 3) and the variance of each pixel's mean."""

    mean: np.ndarray
    var: np.ndarray
    seconds: float


def render_fiiray(scene: fiiray.Scene, size: int, spp: int, max_depth: int, seed: int) -> Estimate:
    settings: dict[str, Any] = {
        "width": size,
        "height": size,
        "filter": "box",
        "sampler": "independent",
        "max_depth": max_depth,
    }
    start = time.perf_counter()
    chunk = fiiray.render_chunk(scene, settings, samples=(0, spp), seed=seed)
    radiance, weight, radiance_sq = chunk.radiance, chunk.weight, chunk.radiance_sq
    seconds = time.perf_counter() - start
    n = weight[..., None]
    mean = radiance / n
    # Box filter weights are 1 per sample, so n is the sample count.
    var = np.maximum(radiance_sq / n - mean**2, 0.0) / n
    return Estimate(mean, var, seconds)


def render_mitsuba(
    mi: Any, scene_dict: dict[str, Any], spp: int, batches: int, first_seed: int = 0
) -> Estimate:
    """Mitsuba's image in ``batches`` independent renders (seeds from ``first_seed`` on)."""
    scene = mi.load_dict(scene_dict)
    per_batch = max(1, spp // batches)
    start = time.perf_counter()
    images = np.stack(
        [
            np.array(mi.render(scene, spp=per_batch, seed=first_seed + b), dtype=np.float64)
            for b in range(batches)
        ]
    )
    seconds = time.perf_counter() - start
    mean = images.mean(axis=0)
    var = images.var(axis=0, ddof=1) / batches
    return Estimate(mean, var, seconds)


def render_luxcore(config: Path, spp: int, batches: int, first_seed: int = 1) -> Estimate:
    """LuxCore's image in ``batches`` independent runs (each its own process and seed)."""
    start = time.perf_counter()
    images = [
        render_in_subprocess(
            config, "--spp", str(max(1, spp // batches)), "--seed", str(first_seed + b)
        )["images"][0].astype(np.float64)
        for b in range(batches)
    ]
    seconds = time.perf_counter() - start
    stack = np.stack(images)
    return Estimate(stack.mean(axis=0), stack.var(axis=0, ddof=1) / batches, seconds)


def check_orientation(a: np.ndarray, b: np.ndarray) -> str:
    """Which flip of ``b`` matches ``a`` best: 'none' unless the camera conversion mirrors.

    The Cornell boxes are asymmetric both ways (red wall on the left, light at the top, blocks
    or spheres of different sizes), so a mirrored image would match a flipped one far better.
    """
    flips = {
        "none": b,
        "horizontal": b[:, ::-1],
        "vertical": b[::-1, :],
        "both": b[::-1, ::-1],
    }
    errors = {name: float(np.mean((a - f) ** 2)) for name, f in flips.items()}
    return min(errors, key=errors.__getitem__)


@dataclass
class Comparison:
    name: str
    spp: int
    size: int
    max_depth: int
    fiiray: Estimate
    peer: Estimate
    peer_name: str
    orientation: str

    def channel_rows(self) -> list[tuple[str, float, float, float, float, float]]:
        """Per channel: fiiRay mean, peer mean, relative difference, its standard error, z."""
        rows = []
        pixels = self.fiiray.mean.shape[0] * self.fiiray.mean.shape[1]
        for c, label in enumerate(CHANNELS):
            f = float(self.fiiray.mean[..., c].mean())
            m = float(self.peer.mean[..., c].mean())
            se = float(np.sqrt(self.fiiray.var[..., c].sum() + self.peer.var[..., c].sum()))
            se /= pixels
            rows.append((label, f, m, f / m - 1, se / m, (f - m) / se))
        return rows

    def rel_mse(self) -> tuple[float, float]:
        """relMSE between the images, and what noise alone would give (its expectation)."""
        m = self.peer.mean
        denom = m**2 + REL_MSE_EPS
        measured = float(np.mean((self.fiiray.mean - m) ** 2 / denom))
        noise = float(np.mean((self.fiiray.var + self.peer.var) / denom))
        return measured, noise

    def mean_z2(self) -> float:
        """Mean over pixels and channels of the squared per-pixel z-score (1 when they agree)."""
        floor = (ROUNDING_FLOOR * np.abs(self.peer.mean)) ** 2
        var = self.fiiray.var + self.peer.var + floor
        ok = var > 0  # black in both, exactly
        z2 = (self.fiiray.mean - self.peer.mean) ** 2
        return float(np.mean(z2[ok] / var[ok]))


def compare(
    path: Path,
    size: int,
    spp: int,
    batches: int,
    variant: str,
    max_depth: int | None = None,
    seed: int = 1,
) -> Comparison:
    """Render ``path`` with both renderers (``max_depth`` defaults to the scene's); ``seed``
    picks fiiRay's seed and Mitsuba's first batch seed, so comparisons can be independent."""
    description = parse_scene(path)
    max_depth = description.settings.max_depth if max_depth is None else max_depth
    scene = fiiray.load_scene(path)
    fi = render_fiiray(scene, size, spp, max_depth, seed=seed)
    mi = import_mitsuba(variant)
    scene_dict = to_mitsuba(mi, description, width=size, height=size, spp=spp, max_depth=max_depth)
    mt = render_mitsuba(mi, scene_dict, spp, batches, first_seed=1000 * seed)
    return Comparison(
        path.stem, spp, size, max_depth, fi, mt, "Mitsuba", check_orientation(fi.mean, mt.mean)
    )


LUXCORE_DEPTH = 64


def compare_luxcore(path: Path, size: int, spp: int, batches: int, engine: str) -> Comparison:
    """fiiRay `path` against a LuxCore engine at max_depth LUXCORE_DEPTH, on the rows LuxCore
    returns (all but the bottom one, see luxcore_render)."""
    description = parse_scene(path)
    fi = render_fiiray(fiiray.load_scene(path), size, spp, LUXCORE_DEPTH, seed=2)
    with tempfile.TemporaryDirectory() as tmp:
        config = write_luxcore_scene(
            description, Path(tmp), width=size, height=size, max_depth=LUXCORE_DEPTH, engine=engine
        )
        lx = render_luxcore(config, spp, batches)
    rows = lx.mean.shape[0]
    fi = Estimate(fi.mean[:rows], fi.var[:rows], fi.seconds)
    name = f"{path.stem}-luxcore-{engine.lower()}"
    orientation = check_orientation(fi.mean, lx.mean)
    return Comparison(name, spp, size, LUXCORE_DEPTH, fi, lx, f"LuxCore {engine}", orientation)


# Short paths isolate the path-length convention: 1 = emitters seen directly, 2 = direct light
# only, 3 = one indirect bounce. An off-by-one would change the image mean by tens of percent.
DEPTH_CHECK = (1, 2, 3)
DEPTH_CHECK_SIZE = 32
DEPTH_CHECK_SPP = 4096


def depth_check(variant: str, batches: int) -> list[Comparison]:
    return [
        # Own seeds per row: with shared samples the light's edge pixels, whose coverage noise
        # dominates these small images' means, would make every row err the same way.
        compare(
            SCENES[0],
            DEPTH_CHECK_SIZE,
            DEPTH_CHECK_SPP,
            batches,
            variant,
            max_depth=depth,
            seed=10 + depth,
        )
        for depth in DEPTH_CHECK
    ]


def side_by_side(comparison: Comparison, scale: int = 4) -> np.ndarray:
    """fiiRay | peer | 4 x |difference|, each upscaled ``scale`` times (nearest)."""
    gap = np.ones((comparison.fiiray.mean.shape[0], 2, 3))
    diff = 4 * np.abs(comparison.fiiray.mean - comparison.peer.mean)
    row = np.concatenate([comparison.fiiray.mean, gap, comparison.peer.mean, gap, diff], axis=1)
    return np.repeat(np.repeat(row, scale, axis=0), scale, axis=1)


def report(
    comparisons: Sequence[Comparison], depths: Sequence[Comparison], variant: str, out: Path
) -> str:
    mi = import_mitsuba(variant)
    lines = [
        "# fiiRay against Mitsuba 3 and LuxCore",
        "",
        "Written by `python -m bench.peers.agreement`. All renderers: box filter, independent "
        "sampler, Russian roulette from depth 3; fiiRay's `path` integrator. Mitsuba "
        f"{mi.__version__} (`{variant}`) at the scene's max_depth; LuxCore "
        f"(PATHCPU and BIDIRCPU) at max_depth {LUXCORE_DEPTH}, compared without the image's "
        "bottom row (LuxCore's picture sits one row lower). The converters are "
        "`bench/peers/mitsuba_scene.py` and `bench/peers/luxcore_scene.py`.",
        "",
        "z = difference / standard error (from fiiRay's radiance_sq and the spread of the "
        "peer's batch means); |z| < 3 is agreement within the noise. relMSE = mean((f - m)^2 / "
        f"(m^2 + {REL_MSE_EPS})); 'noise' is what it would be from the two images' noise alone. "
        "Mean z^2 is over pixels and channels (1 when the images differ only by noise). The "
        "three channels' z move together (the same paths carry all three), so each table is "
        "about one test, not three.",
        "",
    ]
    for c in comparisons:
        measured, noise = c.rel_mse()
        peer = c.peer_name
        lines += [
            f"## {c.name}: fiiRay against {peer}",
            "",
            f"{c.size}x{c.size}, {c.spp} spp, max_depth {c.max_depth}; fiiRay "
            f"{c.fiiray.seconds:.1f} s, {peer} {c.peer.seconds:.1f} s. Orientation check "
            f"(best-matching flip of {peer}'s image): **{c.orientation}**.",
            "",
            f"| channel | fiiRay mean | {peer} mean | fiiRay / {peer} − 1 | std. error | z |",
            "|---|---|---|---|---|---|",
        ]
        for label, f, m, rel, se, z in c.channel_rows():
            lines.append(
                f"| {label} | {f:.5f} | {m:.5f} | {rel * 100:+.3f}% | {se * 100:.3f}% | {z:+.2f} |"
            )
        lines += [
            "",
            f"relMSE {measured:.3e} (noise alone: {noise:.3e}); mean per-pixel z^2 "
            f"{c.mean_z2():.3f}.",
            "",
            f"![{c.name}: fiiRay | {peer} | 4x difference](peers-{c.name}.png)",
            "",
            f"fiiRay | {peer} | 4 × |difference|",
            "",
        ]
    lines += [
        "## Path-length convention",
        "",
        f"{SCENES[0].stem} at {DEPTH_CHECK_SIZE}x{DEPTH_CHECK_SIZE}, {DEPTH_CHECK_SPP} spp, "
        "with short paths: max_depth 1 shows only the light, 2 adds direct light, 3 one "
        "indirect bounce. Both renderers count path segments the same way if every row agrees.",
        "",
        "| max_depth | channel | fiiRay mean | Mitsuba mean | fiiRay / Mitsuba − 1 | z |",
        "|---|---|---|---|---|---|",
    ]
    for c in depths:
        for label, f, m, rel, _se, z in c.channel_rows():
            lines.append(
                f"| {c.max_depth} | {label} | {f:.5f} | {m:.5f} | {rel * 100:+.3f}% | {z:+.2f} |"
            )
    lines.append("")
    text = "\n".join(lines)
    out.write_text(text, encoding="utf-8")
    return text


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spp", type=int, default=4096, help="samples per pixel (both)")
    parser.add_argument("--size", type=int, default=64, help="image side in pixels")
    parser.add_argument(
        "--batches", type=int, default=16, help="peer batches, for their variance estimates"
    )
    parser.add_argument("--variant", default=DEFAULT_VARIANT, help="Mitsuba variant")
    parser.add_argument("--out", type=Path, default=RESULTS / "peers-agreement.md")
    args = parser.parse_args(argv)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    comparisons = []
    for path in SCENES:
        comparison = compare(path, args.size, args.spp, args.batches, args.variant)
        png = args.out.parent / f"peers-{comparison.name}.png"
        fiiray.write_image(png, side_by_side(comparison))
        comparisons.append(comparison)
    for path in SCENES:
        for engine in ENGINES:
            comparison = compare_luxcore(path, args.size, args.spp, args.batches // 2, engine)
            png = args.out.parent / f"peers-{comparison.name}.png"
            fiiray.write_image(png, side_by_side(comparison))
            comparisons.append(comparison)
    depths = depth_check(args.variant, args.batches)
    print(report(comparisons, depths, args.variant, args.out))
    # Exit status for scripts: 1 if an image is mirrored or a channel mean is off by more than
    # 4 standard errors (3 channels x 2 scenes make |z| > 4 by chance about once in 2600 runs).
    bad = [
        c.name
        for c in [*comparisons, *depths]
        if c.orientation != "none" or any(abs(row[5]) > 4 for row in c.channel_rows())
    ]
    if bad:
        print(f"disagreement beyond the noise: {', '.join(bad)}")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Render a scene written by ``bench.peers.luxcore_scene`` with LuxCore, in a process of its own.

``python -m bench.peers.luxcore_render CONFIG OUT.npz (--spp N | --snapshots 5,15,60)``

With --spp the render stops after N samples per pixel; with --snapshots the film is read at
each of those times (seconds since rendering started, scene loading excluded). OUT.npz holds
``images`` (snapshots x (H - 1) x W x 3, float32 linear radiance, row 0 at the top: all rows
but the bottom one, see _film_image), ``seconds`` and
``samples`` (passes done) at each snapshot. Only numpy and pyluxcore are imported here (see
luxcore_scene for why).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

# A snapshot is read within this long of its time.
POLL_SECONDS = 0.02


def render_in_subprocess(config: Path, *options: str) -> dict[str, np.ndarray]:
    """Run this module on `config` with `options` (--spp N or --snapshots ...) in a process of
    its own; returns what it wrote (images, seconds, samples)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "luxcore.npz"
        subprocess.run(
            [sys.executable, "-m", "bench.peers.luxcore_render", str(config), str(out), *options],
            check=True,
            capture_output=True,
            cwd=Path(__file__).resolve().parents[2],
        )
        with np.load(out) as data:
            return {name: data[name] for name in data.files}


def _film_image(session, width: int, height: int, pyluxcore) -> np.ndarray:
    buffer = np.zeros(width * height * 3, dtype=np.float32)
    session.GetFilm().GetOutputFloat(pyluxcore.FilmOutputType.RGB, buffer)
    # LuxCore's film rows start at the bottom, and its picture sits one row lower than fiiRay's
    # and Mitsuba's (measured: its top row stays black and every other row matches the row
    # above it in theirs). Rows 0 .. height - 2 of the image are therefore returned.
    return buffer.reshape(height, width, 3)[::-1][1:].copy()


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("config", type=Path)
    parser.add_argument("out", type=Path)
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--spp", type=int)
    mode.add_argument("--snapshots", help="comma-separated seconds")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)

    import pyluxcore

    pyluxcore.Init(lambda message: None)
    os.chdir(args.config.parent)  # the config names its scene and PLY files relatively
    props = pyluxcore.Properties(args.config.name)
    props.Set(pyluxcore.Property("renderengine.seed", [args.seed]))
    if args.spp is not None:
        props.Set(pyluxcore.Property("batch.haltspp", [args.spp]))
    config = pyluxcore.RenderConfig(props)
    width, height = config.GetFilmSize()[:2]
    session = pyluxcore.RenderSession(config)
    times = [] if args.snapshots is None else [float(t) for t in args.snapshots.split(",")]

    images, seconds, samples = [], [], []
    session.Start()
    start = time.perf_counter()

    def snapshot() -> None:
        session.UpdateStats()
        stats = session.GetStats()
        images.append(_film_image(session, width, height, pyluxcore))
        seconds.append(time.perf_counter() - start)
        samples.append(stats.Get("stats.renderengine.pass").GetInt())

    if args.spp is not None:
        while not session.HasDone():
            time.sleep(POLL_SECONDS)
            session.UpdateStats()
        snapshot()
    else:
        for t in times:
            while time.perf_counter() - start < t:
                time.sleep(POLL_SECONDS)
            snapshot()
    session.Stop()
    np.savez(
        args.out,
        images=np.stack(images),
        seconds=np.array(seconds),
        samples=np.array(samples),
    )
    return 0


if __name__ == "__main__":
    code = main()
    # pyluxcore 2.11's wheel crashes in its static destructors at interpreter exit, after the
    # results are written: leave without running them.
    os._exit(code)

"""(f) Farm overhead: the same job through the service with one local worker using both cores,
versus `fiiray render` with both cores; and the time from submit to the first preview.

Both sides are timed as a user sees them: `fiiray render` from process start to the written
image (it loads the scene itself), the farm from POST /jobs to the job's finished state (the
worker loads the scene for the first job only: that job is reported separately as "cold").
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import time

from bench.config import BenchConfig, Section
from bench.farm_service import LocalFarm
from bench.report import table


def _time_cli(cfg: BenchConfig, size: int, spp: int) -> float:
    scene = cfg.repo_root / "scenes" / "cornell-box" / "cornell-box.xml"
    out = cfg.tmp_dir / "farm-reference.exr"
    start = time.perf_counter()
    subprocess.run(
        [
            sys.executable,
            "-m",
            "fiiray.cli",
            "render",
            str(scene),
            "-o",
            str(out),
            "--spp",
            str(spp),
            "--resolution",
            f"{size}x{size}",
            "-q",
        ],
        check=True,
    )
    return time.perf_counter() - start


def _first_preview(farm: LocalFarm, body: dict) -> tuple[float, float]:
    """(seconds to the first `image` event, seconds to finished) of a new job."""
    start = time.perf_counter()
    job = farm.submit(body)
    first = float("nan")
    with farm.client.stream("GET", f"/api/v1/jobs/{job['id']}/events") as r:
        kind = ""
        for line in r.iter_lines():
            if line.startswith("event:"):
                kind = line.split(":", 1)[1].strip()
            elif (
                line.startswith("data:")
                and kind == "image"
                and first != first  # still NaN: no preview yet
                and json.loads(line[5:])["image_version"] > 0
            ):
                first = time.perf_counter() - start
            if kind in ("finished", "failed", "cancelled"):
                break
    return first, time.perf_counter() - start


def run(cfg: BenchConfig) -> Section:
    size, spp = (128, 16) if cfg.quick else (512, 64)
    repeats = cfg.repeats
    farm = LocalFarm(cfg.tmp_dir / "farm-data", workers=1)
    try:
        farm.wait_for_workers(1)
        scene_id = farm.upload(cfg.repo_root / "scenes" / "cornell-box")
        modes = {
            "tiles (64 px, 16 spp chunks)": {"mode": "tiles", "tile_size": 64},
            "progressive (4 spp passes)": {"mode": "progressive"},
        }
        rows = []
        cli_times: list[float] = []
        previews: dict[str, list[float]] = {name: [] for name in modes}
        cold = None
        for name, extra in modes.items():
            body = {"scene_id": scene_id, "width": size, "height": size, "stop": {"spp": spp}}
            farm_times = []
            for _ in range(repeats + (1 if cold is None else 0)):
                cli_times.append(_time_cli(cfg, size, spp))
                preview, wall = _first_preview(farm, {**body, **extra})
                if cold is None:
                    cold = (preview, wall)
                    continue
                previews[name].append(preview)
                farm_times.append(wall)
            cli = statistics.median(cli_times)
            rows.append(
                [name, cli, statistics.median(farm_times), statistics.median(farm_times) / cli]
            )
    finally:
        farm.close()
    markdown = "\n".join(
        [
            f"Cornell box, {size}x{size}, {spp} spp, both cores; medians of {repeats} runs, "
            "farm and CLI alternating.",
            "",
            table(["farm mode", "fiiray render (s)", "farm (s)", "farm / render"], rows),
            "",
            table(
                ["submit to first preview", "median (s)", "worst (s)"],
                [[name, statistics.median(p), max(p)] for name, p in previews.items()]
                + [["tiles, first job on a cold worker (it loads the scene)", cold[0], cold[0]]],
            ),
            "",
            "Targets: farm / render <= 1.10; first preview <= 2 s.",
        ]
    )
    return Section("(f) Farm overhead and time to first preview", markdown)

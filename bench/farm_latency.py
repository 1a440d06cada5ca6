"""(p) Farm responsiveness: how long GET /api/v1/jobs, a submission and a cancel take while the
largest frame the farm allows merges, is checkpointed and ends.

The farm's size limit is set to the frame (FIIRAY_MAX_WIDTH/HEIGHT), so the job is the largest
allowed. Protocol-level workers (bench/stress_worker.py) return its tiles as fast as they can,
so that the merger, not rendering, is what runs; they run at the lowest CPU priority (nice 19),
as on a farm they run on other machines, and here they would otherwise take the service's
cores. Another thread lists the jobs without pause, from the start of the merges to the final
images of the cancelled job.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

import numpy as np

from bench.config import BenchConfig, Section
from bench.farm_service import LocalFarm
from bench.latency_probe import Poller, timed
from bench.report import table

WORKERS = 2
TILE = 256
P99_TARGET_MS = 50.0


def run(cfg: BenchConfig) -> Section:
    size, merge_seconds = (1024, 5.0) if cfg.quick else (4096, 30.0)
    farm = LocalFarm(
        cfg.tmp_dir / "latency-data",
        workers=0,
        FIIRAY_MAX_WIDTH=str(size),
        FIIRAY_MAX_HEIGHT=str(size),
    )
    workers: list[subprocess.Popen[bytes]] = []
    try:
        env = {**os.environ, "FIIRAY_REDIS_URL": farm.redis_url()}
        workers = [
            subprocess.Popen(
                ["nice", "-n", "19", sys.executable, "-m", "bench.stress_worker", f"l{i}"], env=env
            )
            for i in range(WORKERS)
        ]
        farm.wait_for_workers(WORKERS)
        scene_id = farm.upload(cfg.repo_root / "scenes" / "cornell-box")
        poller = Poller(farm.url, "idle")
        time.sleep(1.0)
        body = {
            "scene_id": scene_id,
            "width": size,
            "height": size,
            "tile_size": TILE,
            "samples_per_chunk": 1,
            "stop": {"spp": 1024},
        }
        poller.mark("merging")
        job, submit_seconds = timed(lambda: farm.submit(body))
        time.sleep(merge_seconds)
        small = {"scene_id": scene_id, "width": 16, "height": 16, "stop": {"spp": 1}}
        _, second_seconds = timed(lambda: farm.submit(small))
        merged = farm.client.get(f"/api/v1/jobs/{job['id']}").json()["chunks"]["done"]
        r, cancel_seconds = timed(lambda: farm.client.post(f"/api/v1/jobs/{job['id']}/cancel"))
        r.raise_for_status()
        poller.mark("writing the final images")
        final = cfg.tmp_dir / "latency-data" / "jobs" / job["id"] / "image.png"
        deadline = time.monotonic() + 600
        while not final.exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        durations = poller.stop()
    finally:
        for w in workers:
            w.kill()
        farm.close()
    tile_mb = TILE * TILE * 7 * 8 / 1e6  # radiance, weight, radiance squared: float64
    rows = [
        [
            phase,
            len(d),
            float(np.percentile(d, 50)) * 1000,
            float(np.percentile(d, 90)) * 1000,
            float(np.percentile(d, 99)) * 1000,
            float(d.max()) * 1000,
        ]
        for phase, d in durations.items()
    ]
    markdown = "\n".join(
        [
            f"A {size}x{size} job (the farm's size limit; {size * size * 64 / 2**30:.2f} GiB of "
            f"merged sums, checkpointed every second) in {TILE}x{TILE} tiles of 1 sample "
            f"({tile_mb:.1f} MB a report), {WORKERS} protocol-level workers (at nice 19) returning "
            f"them as fast as they can; merged {merged:,} tiles in {merge_seconds:.0f} s "
            f"({merged * tile_mb / merge_seconds:.0f} MB/s), then cancelled.",
            "",
            table(
                ["GET /api/v1/jobs while", "answers", "p50 (ms)", "p90 (ms)", "p99 (ms)", "max"],
                rows,
            ),
            "",
            table(
                ["request", "seconds"],
                [
                    ["POST /jobs of the big frame", submit_seconds],
                    ["POST /jobs of a small one during the merges", second_seconds],
                    ["cancel during the merges", cancel_seconds],
                ],
            ),
            "",
            f"Target: GET /api/v1/jobs p99 <= {P99_TARGET_MS:.0f} ms while the frame merges.",
        ]
    )
    return Section("(p) Farm responsiveness while the largest frame merges", markdown)

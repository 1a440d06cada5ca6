"""(g) Scheduler stress: many concurrent clients and many tiny chunks through the real
scheduler, Redis and merger (as Flamenco and OpenCue keep a stresser). The workers return empty
buffers (bench/stress_worker.py) so that rendering does not hide the farm's own costs.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time

import numpy as np
import redis

from bench.config import BenchConfig, Section
from bench.farm_service import LocalFarm
from bench.report import new_figure, save_figure, table

WORKERS = 2
CLIENTS = 8


def run(cfg: BenchConfig) -> Section:
    jobs_per_client = 1 if cfg.quick else 3
    # 32x32 pixels in 4x4 tiles x 8 rounds of 1 sample: 512 chunks per job.
    body = {
        "width": 32,
        "height": 32,
        "tile_size": 4,
        "samples_per_chunk": 1,
        "stop": {"spp": 8},
        "mode": "tiles",
    }
    farm = LocalFarm(
        cfg.tmp_dir / "stress-data",
        workers=0,
        FIIRAY_QUEUE_AHEAD="64",
        FIIRAY_CHECKPOINT_INTERVAL="0.5",
    )
    workers = []
    try:
        redis_url = farm.redis_url()
        # The URL carries the farm's Redis password: by environment, not in `ps`.
        env = {**os.environ, "FIIRAY_REDIS_URL": redis_url}
        workers = [
            subprocess.Popen([sys.executable, "-m", "bench.stress_worker", f"s{i}"], env=env)
            for i in range(WORKERS)
        ]
        farm.wait_for_workers(WORKERS)
        scene_id = farm.upload(cfg.repo_root / "scenes" / "cornell-box")
        r = redis.Redis.from_url(redis_url)
        stats_before = r.info("stats")
        job_ids: list[str] = []
        lock = threading.Lock()

        def client() -> None:
            for _ in range(jobs_per_client):
                job = farm.submit({"scene_id": scene_id, **body})
                with lock:
                    job_ids.append(job["id"])

        start = time.perf_counter()
        threads = [threading.Thread(target=client) for _ in range(CLIENTS)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        done = [farm.wait(j, poll=0.05) for j in job_ids]
        wall = time.perf_counter() - start
        stats_after = r.info("stats")
        chunks = sum(j["chunks"]["done"] for j in done)
        latencies = []
        for job_id in job_ids:
            for record in r.hvals(f"fiiray:job:{job_id}:chunks"):
                c = json.loads(record)
                latencies.append(c["finished_at"] - c["issued_at"])
    finally:
        for w in workers:
            w.kill()
        farm.close()
    moved = (
        stats_after["total_net_input_bytes"]
        - stats_before["total_net_input_bytes"]
        + stats_after["total_net_output_bytes"]
        - stats_before["total_net_output_bytes"]
    )
    lat = np.array(latencies) * 1000
    fig, ax = new_figure(6, 3.5)
    ax.hist(lat, bins=60, color="#3b7dd8")
    ax.set_xlabel("chunk latency, queued to merged (ms)")
    ax.set_ylabel("chunks")
    ax.set_yscale("log")
    plot = save_figure(fig, cfg.results_dir / "stress-latency.png")
    rows = [
        ["clients x jobs", f"{CLIENTS} x {jobs_per_client}"],
        ["chunks merged", chunks],
        ["wall time (s)", wall],
        ["chunks per second", chunks / wall],
        ["bytes through Redis per chunk", moved / chunks],
        ["latency p50 (ms)", float(np.percentile(lat, 50))],
        ["latency p90 (ms)", float(np.percentile(lat, 90))],
        ["latency p99 (ms)", float(np.percentile(lat, 99))],
    ]
    markdown = "\n".join(
        [
            f"{WORKERS} protocol-level workers, 4x4-pixel 1-sample chunks, queue ahead 64. "
            "Latency counts from the chunk entering the queue to its result being merged "
            "(checkpoints every 0.5 s are not waited for).",
            "",
            table(["", "value"], rows),
            "",
            "Target: >= 1000 chunks/s.",
        ]
    )
    return Section("(g) Scheduler stress", markdown, plots=[plot])

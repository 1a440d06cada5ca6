"""Reads and control requests answer at once while the farm merges and checkpoints a big frame.

A protocol-level worker (bench/stress_worker.py, a process of its own) returns 512x512 tiles
of a 2048x1024 frame as fast as it can: 15 MB of sums a report, a 128 MiB frame checkpointed as
often as the farm can, and on cancel final images of 2 megapixels. Meanwhile another thread
lists the jobs without pause (bench/farm_latency.py measures the same at the largest size).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from farm_harness import REPO, SCENES, served_farm

from bench.latency_probe import Poller, timed

WIDTH, HEIGHT, TILE = 2048, 1024, 512
# Generous for a 2-core machine shared with other work (p99 70-150 ms at load average 11);
# a listing that waits for a merge takes seconds.
P99_BOUND = 0.3
ACTION_BOUND = 1.0


def test_reads_and_cancel_answer_at_once_while_a_big_frame_merges(tmp_path: Path, redis_url):
    env = {**os.environ, "FIIRAY_REDIS_URL": redis_url, "PYTHONPATH": str(REPO)}
    with served_farm(tmp_path, redis_url) as farm:
        # At the lowest priority, as bench part (p): on a farm workers have machines of their own.
        command = ["nice", "-n", "19", sys.executable, "-m", "bench.stress_worker", "big"]
        worker = subprocess.Popen(command, env=env)
        try:
            scene_id = farm.upload(SCENES / "cornell-box")
            poller = Poller(farm.url, "merging")
            body = {
                "scene_id": scene_id,
                "width": WIDTH,
                "height": HEIGHT,
                "tile_size": TILE,
                "samples_per_chunk": 2,
                "stop": {"spp": 64},
            }
            created, submit_seconds = timed(lambda: farm.client.post("/api/v1/jobs", json=body))
            assert created.status_code == 201, created.text
            job_id = created.json()["id"]
            # Until several tiles merged (and were checkpointed), and a second
            # job was submitted meanwhile.
            farm.wait_for(lambda: farm.job(job_id)["chunks"]["done"] >= 4, 60, "merges")
            small = {"scene_id": scene_id, "width": 8, "height": 8, "stop": {"spp": 1}}
            second, second_seconds = timed(lambda: farm.client.post("/api/v1/jobs", json=small))
            assert second.status_code == 201, second.text
            farm.wait_for(lambda: farm.job(job_id)["chunks"]["done"] >= 8, 60, "merges")
            cancelled, cancel_seconds = timed(
                lambda: farm.client.post(f"/api/v1/jobs/{job_id}/cancel")
            )
            assert cancelled.status_code == 200 and cancelled.json()["state"] == "cancelled"
            # The final images of the cancelled frame are written meanwhile; then it serves
            # them from disk.
            farm.wait_for(
                lambda: (Path(farm.data) / "jobs" / job_id / "image.png").exists(), 60, "image"
            )
            durations = poller.stop()["merging"]
        finally:
            worker.kill()
            worker.wait()
        done = farm.job(job_id)
        assert done["samples_done"] == done["chunks"]["done"] * 2 * TILE**2 / (WIDTH * HEIGHT)
        assert farm.image(job_id).shape[:2] == (HEIGHT, WIDTH)
    p99 = float(np.percentile(durations, 99))
    worst = f"worst {durations.max():.2f} s of {len(durations)}"
    assert p99 <= P99_BOUND, f"GET /jobs p99 {p99 * 1000:.0f} ms, {worst}"
    assert len(durations) >= 50, worst
    for what, seconds in [
        ("POST /jobs of the big frame", submit_seconds),
        ("POST /jobs during its merges", second_seconds),
        ("cancel", cancel_seconds),
    ]:
        assert seconds <= ACTION_BOUND, f"{what} took {seconds:.2f} s"

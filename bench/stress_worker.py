"""A worker for the stresser: speaks the farm protocol like `fiiray worker` but returns empty
buffers of the right shape instead of rendering, so the scheduler, Redis and the merger are
what is measured. Run as `FIIRAY_REDIS_URL=URL python -m bench.stress_worker WORKER_ID` (the URL
may carry a password: not on the command line)."""

from __future__ import annotations

import os
import sys
import time

import numpy as np
import redis

from fiiray import farm_protocol as fp
from fiiray.render import ChunkBuffers


def _empty(task: fp.ChunkTask) -> ChunkBuffers:
    x0, y0, x1, y1 = task.rect
    h, w = y1 - y0, x1 - x0
    return ChunkBuffers(
        radiance=np.zeros((h, w, 3)),
        weight=np.full((h, w), float(task.samples[1])),
        radiance_sq=np.zeros((h, w, 3)),
        rect=task.rect,
        samples=task.samples,
    )


def main() -> None:
    url, worker_id = os.environ["FIIRAY_REDIS_URL"], sys.argv[1]
    client = redis.Redis.from_url(url)
    client.sadd(fp.WORKERS_SET, worker_id)
    client.hset(fp.worker_key(worker_id), mapping={"last_seen": time.time(), "host": "stress"})
    last_beat = time.monotonic()
    while True:
        answer = client.xreadgroup(
            fp.CHUNK_GROUP, worker_id, {fp.CHUNK_STREAM: ">"}, count=1, block=1000
        )
        if time.monotonic() - last_beat > 1.0:
            client.hset(fp.worker_key(worker_id), "last_seen", time.time())
            last_beat = time.monotonic()
        if not answer:
            continue
        entry_id, fields = answer[0][1][0]
        task = fp.ChunkTask.from_fields(fields)
        report = fp.ChunkReport(
            fp.REPORT_DONE,
            task.chunk_id,
            task.job_id,
            task.attempt,
            entry_id.decode(),
            worker_id,
            buffers=fp.encode_buffers(_empty(task)),
        )
        client.xadd(fp.REPORT_STREAM, report.to_fields())


if __name__ == "__main__":
    main()

"""Where the farm's state lives in Redis, besides the two streams of farm_protocol.

fiiray:jobs                  set of job ids
fiiray:job:{id}              hash: state (what workers read), spec (JSON), record (JSON)
fiiray:job:{id}:chunks       hash: chunk id -> chunk record (JSON)

The chunk stream entries of a job's queued chunks are found by scanning the stream, which only
holds entries not yet acknowledged (acknowledged entries are deleted).
"""

from __future__ import annotations

import json
from typing import Any

import redis

from fiiray.farm_protocol import job_key
from fiiray.service.chunk_state_machine import Chunk
from fiiray.service.job import Job, JobSpec

JOBS_SET = "fiiray:jobs"


def chunks_key(job_id: str) -> str:
    return f"fiiray:job:{job_id}:chunks"


def save_job(pipe: redis.client.Pipeline, job: Job, *, with_spec: bool = False) -> None:
    fields: dict[str, str] = {
        "state": job.state,
        "record": json.dumps(job.state_record()),
    }
    if with_spec:
        fields["spec"] = json.dumps(job.spec.to_record())
        pipe.sadd(JOBS_SET, job.job_id)
    pipe.hset(job_key(job.job_id), mapping=fields)


def save_chunks(pipe: redis.client.Pipeline, job_id: str, chunks: list[Chunk]) -> None:
    if chunks:
        pipe.hset(
            chunks_key(job_id),
            mapping={c.chunk_id: json.dumps(c.to_record()) for c in chunks},
        )


def delete_job(pipe: redis.client.Pipeline, job_id: str) -> None:
    pipe.srem(JOBS_SET, job_id)
    pipe.delete(job_key(job_id), chunks_key(job_id))


def load_jobs(r: redis.Redis) -> list[tuple[JobSpec, dict[str, Any], list[Chunk]]]:
    """Every job's spec, state record and chunk records."""
    out = []
    for raw_id in sorted(r.smembers(JOBS_SET)):
        job_id = raw_id.decode()
        fields = r.hgetall(job_key(job_id))
        if b"spec" not in fields:
            continue
        spec = JobSpec.from_record(json.loads(fields[b"spec"]))
        record = json.loads(fields[b"record"])
        chunks = [Chunk.from_record(json.loads(v)) for v in r.hvals(chunks_key(job_id))]
        out.append((spec, record, chunks))
    return out

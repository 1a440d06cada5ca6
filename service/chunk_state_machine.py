"""A chunk's life: queued (on the chunk stream) -> done, or failed, or cancelled.

A queued chunk is re-queued as a new attempt (a new stream entry) when its worker is gone, when
its entry sat unanswered past the visibility timeout, when a worker declines or hands it back,
or when it failed on fewer than MAX_FAILED_WORKERS workers. Results are deterministic, so the
first result of any attempt is the chunk's result; later ones are duplicates and are dropped.
Times are passed in, never read from a clock, so the transitions are tested with a fake clock.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

# A chunk that failed on this many different workers fails its job, as established farms do: by
# then the failure is the scene's or the job's, not one machine's.
MAX_FAILED_WORKERS = 3


class ChunkState(StrEnum):
    QUEUED = "queued"
    DONE = "done"
    FAILED = "failed"
    CANCELLED = "cancelled"


class FailOutcome(StrEnum):
    RETRY = "retry"  # re-queue on another worker
    FAILED = "failed"  # the chunk (and so its job) has failed


@dataclass
class Chunk:
    chunk_id: str
    job_id: str
    region: int
    round: int
    rect: tuple[int, int, int, int]
    samples: tuple[int, int]
    state: ChunkState = ChunkState.QUEUED
    attempt: int = 0
    entry_id: str = ""  # the chunk stream entry of the current attempt
    issued_at: float = 0.0
    finished_at: float | None = None
    failed_workers: list[str] = field(default_factory=list)
    errors: list[dict[str, Any]] = field(default_factory=list)  # {worker, attempt, error, at}

    @property
    def pixel_samples(self) -> int:
        x0, y0, x1, y1 = self.rect
        return (x1 - x0) * (y1 - y0) * self.samples[1]

    def complete(self, now: float) -> bool:
        """Record the chunk's result; False if it was not waiting for one (a duplicate, or
        the chunk was cancelled or failed meanwhile), in which case the result is dropped."""
        if self.state is not ChunkState.QUEUED:
            return False
        self.state = ChunkState.DONE
        self.finished_at = now
        return True

    def fail(self, worker_id: str, attempt: int, error: str, now: float) -> FailOutcome:
        """A worker failed the chunk: keep the error, then retry elsewhere or give up."""
        self.errors.append({"worker": worker_id, "attempt": attempt, "error": error, "at": now})
        if worker_id not in self.failed_workers:
            self.failed_workers.append(worker_id)
        if len(self.failed_workers) >= MAX_FAILED_WORKERS:
            self.state = ChunkState.FAILED
            self.finished_at = now
            return FailOutcome.FAILED
        return FailOutcome.RETRY

    def requeue(self, entry_id: str, now: float) -> None:
        """Start a new attempt under a new stream entry (the old entry is acknowledged)."""
        if self.state is not ChunkState.QUEUED:
            raise ValueError(f"chunk {self.chunk_id} is {self.state}, not queued")
        self.attempt += 1
        self.entry_id = entry_id
        self.issued_at = now

    def cancel(self, now: float) -> None:
        if self.state is ChunkState.QUEUED:
            self.state = ChunkState.CANCELLED
            self.finished_at = now

    def last_error(self) -> str:
        return self.errors[-1]["error"] if self.errors else ""

    def to_record(self) -> dict[str, Any]:
        return {
            "chunk_id": self.chunk_id,
            "job_id": self.job_id,
            "region": self.region,
            "round": self.round,
            "rect": list(self.rect),
            "samples": list(self.samples),
            "state": self.state.value,
            "attempt": self.attempt,
            "entry_id": self.entry_id,
            "issued_at": self.issued_at,
            "finished_at": self.finished_at,
            "failed_workers": self.failed_workers,
            "errors": self.errors,
        }

    @classmethod
    def from_record(cls, r: dict[str, Any]) -> Chunk:
        return cls(
            chunk_id=r["chunk_id"],
            job_id=r["job_id"],
            region=int(r["region"]),
            round=int(r["round"]),
            rect=tuple(r["rect"]),  # type: ignore[arg-type]
            samples=tuple(r["samples"]),  # type: ignore[arg-type]
            state=ChunkState(r["state"]),
            attempt=int(r["attempt"]),
            entry_id=r["entry_id"],
            issued_at=float(r["issued_at"]),
            finished_at=r["finished_at"],
            failed_workers=list(r["failed_workers"]),
            errors=list(r["errors"]),
        )

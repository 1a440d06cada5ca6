"""The chunk state machine and the job's life, with a fake clock (times are plain numbers)."""

from __future__ import annotations

import pytest

from fiiray.service.chunk_state_machine import (
    MAX_FAILED_WORKERS,
    Chunk,
    ChunkState,
    FailOutcome,
)


def chunk() -> Chunk:
    return Chunk("j.0.0", "j", 0, 0, (0, 0, 4, 4), (0, 8), entry_id="1-0", issued_at=0.0)


def test_first_result_counts_and_later_ones_are_duplicates():
    c = chunk()
    assert c.complete(5.0) is True
    assert c.state is ChunkState.DONE and c.finished_at == 5.0
    assert c.complete(6.0) is False
    assert c.finished_at == 5.0


def test_retries_on_different_workers_until_the_limit():
    c = chunk()
    assert c.fail("a", 0, "e1", 1.0) is FailOutcome.RETRY
    # The same worker failing again is not a different worker.
    assert c.fail("a", 1, "e2", 2.0) is FailOutcome.RETRY
    assert c.failed_workers == ["a"]
    outcomes = [c.fail(w, 2, f"on {w}", 3.0) for w in ("b", "c")]
    assert outcomes == [FailOutcome.RETRY, FailOutcome.FAILED]
    assert len(c.failed_workers) == MAX_FAILED_WORKERS
    assert c.state is ChunkState.FAILED
    assert [e["error"] for e in c.errors] == ["e1", "e2", "on b", "on c"]
    assert c.last_error() == "on c"


def test_requeue_starts_a_new_attempt():
    c = chunk()
    c.requeue("2-0", 7.0)
    assert (c.attempt, c.entry_id, c.issued_at) == (1, "2-0", 7.0)
    c.complete(8.0)
    with pytest.raises(ValueError, match="not queued"):
        c.requeue("3-0", 9.0)


def test_cancel_only_affects_queued_chunks():
    done, queued = chunk(), chunk()
    done.complete(1.0)
    done.cancel(2.0)
    queued.cancel(2.0)
    assert done.state is ChunkState.DONE and queued.state is ChunkState.CANCELLED


def test_record_round_trip():
    c = chunk()
    c.fail("a", 0, "boom", 1.0)
    c.requeue("5-0", 2.0)
    assert Chunk.from_record(c.to_record()) == c

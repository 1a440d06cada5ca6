"""Finds chunk entries whose worker is gone or that sat unanswered too long.

Workers refresh their heartbeat every few seconds and touch the entry they are rendering (which
resets its idle time in Redis), so an entry is lost when its worker has been silent for
`worker_timeout` or the entry itself has been idle for `visibility_timeout`. Right after the
service starts nothing is judged for `startup_grace` seconds: workers that kept rendering while
the service was down need a moment to be heard from again.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PendingEntry:
    entry_id: str
    worker_id: str
    idle: float  # seconds since the entry was delivered or last touched


@dataclass(frozen=True)
class TimeoutPolicy:
    worker_timeout: float
    visibility_timeout: float
    startup_grace: float


def gone_workers(last_seen: dict[str, float], now: float, policy: TimeoutPolicy) -> set[str]:
    return {w for w, seen in last_seen.items() if now - seen > policy.worker_timeout}


def lost_entries(
    pending: list[PendingEntry],
    last_seen: dict[str, float],
    now: float,
    started_at: float,
    policy: TimeoutPolicy,
) -> list[PendingEntry]:
    """The pending entries to hand to another worker."""
    if now - started_at < policy.startup_grace:
        return []
    gone = gone_workers(last_seen, now, policy)
    return [
        e
        for e in pending
        # A worker that never sent a heartbeat at all is as gone as a silent one.
        if e.worker_id in gone or e.worker_id not in last_seen or e.idle > policy.visibility_timeout
    ]

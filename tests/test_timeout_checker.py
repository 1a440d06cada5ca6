"""Which pending chunk entries are lost, with a fake clock."""

from __future__ import annotations

from fiiray.service.timeout_checker import PendingEntry, TimeoutPolicy, gone_workers, lost_entries

POLICY = TimeoutPolicy(worker_timeout=60.0, visibility_timeout=300.0, startup_grace=10.0)


def test_gone_after_the_worker_timeout():
    seen = {"fresh": 1000.0, "edge": 940.0, "silent": 939.0}
    assert gone_workers(seen, 1000.0, POLICY) == {"silent"}


def test_entries_of_gone_or_unknown_workers_and_idle_entries_are_lost():
    seen = {"alive": 1000.0, "dead": 900.0}
    pending = [
        PendingEntry("1-0", "alive", 5.0),
        PendingEntry("2-0", "dead", 5.0),
        PendingEntry("3-0", "stranger", 5.0),
        PendingEntry("4-0", "alive", 301.0),  # alive, but nobody touched the entry
    ]
    lost = lost_entries(pending, seen, 1000.0, started_at=0.0, policy=POLICY)
    assert [e.entry_id for e in lost] == ["2-0", "3-0", "4-0"]


def test_nothing_is_judged_during_the_startup_grace():
    pending = [PendingEntry("1-0", "dead", 1e6)]
    assert lost_entries(pending, {"dead": 0.0}, 1005.0, started_at=1000.0, policy=POLICY) == []
    assert lost_entries(pending, {"dead": 0.0}, 1011.0, started_at=1000.0, policy=POLICY) != []

"""`fiiray serve` as a process: whatever it starts, it stops."""

from __future__ import annotations

import contextlib
import os
import signal
from pathlib import Path

from farm_harness import FarmHarness


def _children(pid: int) -> list[int]:
    """The processes `pid` started and that still run (its threads' children, from /proc)."""
    found: list[int] = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        found += [int(child) for child in (task / "children").read_text().split()]
    return found


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(") ")[1][0] != "Z"
    except (FileNotFoundError, IndexError):
        return False


def _kill_leftovers(pids: list[int]) -> None:
    # A failing test must not leave workers retrying Redis on the shared machine.
    for pid in pids:
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)


def test_sigterm_stops_everything_serve_started(tmp_path: Path) -> None:
    farm = FarmHarness(tmp_path, redis_url="")
    started: list[int] = []
    try:
        farm.start_service(embedded_redis=True, workers=1)
        farm.wait_for(lambda: farm.client.get("/api/v1/workers").json(), what="the local worker")
        assert farm.service is not None
        started = _children(farm.service.pid)
        assert len(started) == 2, started  # the embedded Redis and the local worker
        farm.service.send_signal(signal.SIGTERM)
        assert farm.service.wait(timeout=30) == 0, farm.service_log()
        farm.wait_for(
            lambda: not any(_alive(pid) for pid in started),
            timeout=30,
            what="the worker and Redis to stop with serve",
        )
    finally:
        farm.close()
        _kill_leftovers([pid for pid in started if _alive(pid)])

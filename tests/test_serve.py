"""`fiiray serve` as a process: whatever it starts, it stops, and its secrets stay private."""

from __future__ import annotations

import contextlib
import os
import signal
import stat
from pathlib import Path

import pytest
import redis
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


def test_the_embedded_redis_has_a_private_password_even_on_loopback(tmp_path: Path) -> None:
    farm = FarmHarness(tmp_path, redis_url="")
    try:
        farm.start_service(embedded_redis=True)
        port = farm.embedded_redis_port()
        secret = farm.data / "redis-password"
        assert stat.S_IMODE(secret.stat().st_mode) == 0o600
        password = secret.read_text().strip()
        assert len(password) >= 24
        with pytest.raises(redis.AuthenticationError):
            redis.Redis(port=port).ping()
        assert redis.Redis(port=port, password=password).ping()
        assert password not in farm.service_log()  # nor printed where logs keep it
    finally:
        farm.close()


def test_local_workers_get_the_redis_password_out_of_sight_of_ps(tmp_path: Path) -> None:
    farm = FarmHarness(tmp_path, redis_url="")
    started: list[int] = []
    try:
        # On all addresses: the case where the password always was there, and was in `ps`.
        farm.start_service(embedded_redis=True, workers=1, host="0.0.0.0")
        farm.wait_for(lambda: farm.client.get("/api/v1/workers").json(), what="the local worker")
        assert farm.service is not None
        started = _children(farm.service.pid)
        password = (farm.data / "redis-password").read_text().strip()
        command_lines = [Path(f"/proc/{pid}/cmdline").read_bytes() for pid in started]
        assert len(command_lines) == 2  # Redis and the worker, which got its URL all the same
        assert not any(password.encode() in line for line in command_lines)
    finally:
        farm.close()
        _kill_leftovers([pid for pid in started if _alive(pid)])

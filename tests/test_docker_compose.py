"""docker/compose.yaml keeps the promises the README makes of it: the API on localhost unless
configured, a healthcheck the workers wait for, and stop grace periods that let a worker hand
its chunk back and the service write its last checkpoint before compose kills them."""

from __future__ import annotations

import re

import yaml
from cli_runner import REPO

from fiiray.cli import build_parser
from fiiray.service.farm import STOP_SECONDS
from fiiray.worker.loop import FAREWELL

COMPOSE = yaml.safe_load((REPO / "docker" / "compose.yaml").read_text())
SERVICES = COMPOSE["services"]


def _seconds(period: str) -> float:
    match = re.fullmatch(r"(\d+)s", period)
    assert match, f"write stop_grace_period in seconds, e.g. 20s, not {period!r}"
    return float(match.group(1))


def test_the_api_is_published_on_localhost_unless_configured() -> None:
    [port] = SERVICES["api"]["ports"]
    assert port == "${FIIRAY_BIND_ADDRESS:-127.0.0.1}:8000:8000"
    assert all("ports" not in SERVICES[name] for name in ("redis", "worker"))


def test_workers_wait_for_a_healthy_api_with_settable_threads() -> None:
    check = SERVICES["api"]["healthcheck"]["test"]
    assert check[:3] == ["CMD", "python", "-c"] and "/api/v1/jobs" in check[3]
    compile(check[3], "healthcheck", "exec")
    assert SERVICES["worker"]["depends_on"]["api"]["condition"] == "service_healthy"
    command = SERVICES["worker"]["command"]
    assert command[command.index("--threads") + 1] == "${FIIRAY_WORKER_THREADS:-0}"


def test_compose_waits_longer_than_a_worker_takes_to_stop() -> None:
    args = build_parser().parse_args(["worker", "--api", "http://api:8000"])
    needed = args.shutdown_grace + FAREWELL
    assert _seconds(SERVICES["worker"]["stop_grace_period"]) > needed
    # The farm loop is given STOP_SECONDS to finish its pass, then the last checkpoint written.
    assert _seconds(SERVICES["api"]["stop_grace_period"]) > STOP_SECONDS

"""Shared fixtures: a real redis-server for the farm's tests (no fakes, no external service)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from fiiray.service.redis_server import RedisServer


@pytest.fixture
def redis_server(tmp_path: Path) -> Iterator[RedisServer]:
    """A fresh redis-server on a free 127.0.0.1 port, data under tmp_path; stopped afterwards."""
    server = RedisServer(tmp_path / "redis")
    server.start()
    try:
        yield server
    finally:
        server.stop()


@pytest.fixture
def redis_url(redis_server: RedisServer) -> str:
    """The URL (redis://127.0.0.1:PORT/0) of the `redis_server` fixture's server."""
    return redis_server.url

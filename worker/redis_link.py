"""The worker's connection to the farm's Redis, found again through the API when it moves.

A farm restarted with its embedded Redis on another port (its kept one was taken) tells the new
URL only through `GET /api/v1/farm`. A worker that learnt its URL there asks again after a few
connection failures in a row, instead of retrying the old address for ever. A URL the user gave
(--redis, $FIIRAY_REDIS_URL) is kept: it was chosen on purpose.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

import redis

log = logging.getLogger("fiiray.worker")

FAILURES_BEFORE_ASKING = 3  # about 1.5 s of failures with two slots retrying once a second
ASK_EVERY = 3.0  # seconds between questions to the API while Redis stays unreachable
# An unreachable host (a machine gone, a dropped packet filter) would otherwise block each
# attempt for the system's connect timeout, minutes.
CONNECT_TIMEOUT = 5.0


def connect(url: str) -> redis.Redis:
    return redis.Redis.from_url(url, socket_connect_timeout=CONNECT_TIMEOUT)


class RedisLink:
    """`client` is the Redis to use now; report each call's outcome with `ok()` / `failed()`.

    `locate` (None: the URL is fixed) answers the farm's current Redis URL; it may raise, then
    the worker keeps retrying and asks again later.
    """

    def __init__(self, url: str, locate: Callable[[], str] | None = None) -> None:
        self.url = url
        self._client = connect(url)
        self._locate = locate
        self._lock = threading.Lock()
        self._failures = 0
        self._asked_at = float("-inf")

    @property
    def client(self) -> redis.Redis:
        return self._client

    def ok(self) -> None:
        self._failures = 0

    def failed(self, error: redis.RedisError) -> None:
        """Count a failed call; after a few in a row, ask where the farm's Redis is now."""
        # A refused command (ResponseError) means Redis is there: nothing to look for.
        unreachable = isinstance(error, redis.ConnectionError | redis.TimeoutError)
        if self._locate is None or not unreachable:
            return
        with self._lock:
            self._failures += 1
            now = time.monotonic()
            if self._failures < FAILURES_BEFORE_ASKING or now - self._asked_at < ASK_EVERY:
                return
            self._asked_at = now
            try:
                url = self._locate()
            except Exception as e:  # the API may be restarting too: ask again later
                log.warning("Redis unreachable, and cannot ask the API where it went: %s", e)
                return
            if url == self.url:
                return
            log.warning("the farm's Redis moved: now using the URL the API gives")
            old, self._client, self.url = self._client, connect(url), url
            self._failures = 0
        old.close()

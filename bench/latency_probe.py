"""Timing a farm's answers: a call's duration, and GET /api/v1/jobs polled from a thread of its
own. Kept apart from the report code (matplotlib), so the tests use it with the test extras."""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Callable
from typing import Any

import httpx
import numpy as np


def timed(call: Callable[[], Any]) -> tuple[Any, float]:
    """call()'s result and the seconds it took."""
    start = time.perf_counter()
    answer = call()
    return answer, time.perf_counter() - start


class Poller:
    """GET /api/v1/jobs in a loop from a thread of its own, timing every answer; `mark` names
    the phase the next answers belong to."""

    def __init__(self, url: str, phase: str) -> None:
        # Without Nagle's algorithm on the client's side too, as a browser's.
        transport = httpx.HTTPTransport(
            socket_options=[(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)]
        )
        self.client = httpx.Client(base_url=url, timeout=120, transport=transport)
        self.phase = phase
        self.durations: dict[str, list[float]] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def mark(self, phase: str) -> None:
        self.phase = phase

    def _run(self) -> None:
        while not self._stop.is_set():
            phase = self.phase
            r, seconds = timed(lambda: self.client.get("/api/v1/jobs"))
            if r.status_code != 200:
                raise RuntimeError(f"GET /api/v1/jobs answered {r.status_code}: {r.text}")
            self.durations.setdefault(phase, []).append(seconds)
            time.sleep(0.005)

    def stop(self) -> dict[str, np.ndarray]:
        self._stop.set()
        self._thread.join()
        self.client.close()
        return {phase: np.array(d) for phase, d in self.durations.items()}

"""Fans job events out from the farm loop's thread to the API's server-sent-event streams."""

from __future__ import annotations

import asyncio
import threading
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Event:
    job_id: str
    kind: str  # progress | image | finished | failed | cancelled
    data: dict[str, Any]


class EventBus:
    # A subscriber that does not keep up loses its oldest events rather than growing without
    # bound; every event carries the whole status, so the next one catches it up.
    QUEUE_SIZE = 256

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._subscribers: list[tuple[asyncio.AbstractEventLoop, asyncio.Queue[Event], str]] = []

    def subscribe(self, job_id: str) -> asyncio.Queue[Event]:
        """Call from the event loop that will read the queue."""
        queue: asyncio.Queue[Event] = asyncio.Queue(self.QUEUE_SIZE)
        with self._lock:
            self._subscribers.append((asyncio.get_running_loop(), queue, job_id))
        return queue

    def unsubscribe(self, queue: asyncio.Queue[Event]) -> None:
        with self._lock:
            self._subscribers = [s for s in self._subscribers if s[1] is not queue]

    def has_subscribers(self, job_id: str) -> bool:
        with self._lock:
            return any(job == job_id for _, _, job in self._subscribers)

    def publish(self, event: Event) -> None:
        """Thread-safe; never blocks."""
        with self._lock:
            targets = [(loop, q) for loop, q, job in self._subscribers if job == event.job_id]
        for loop, queue in targets:
            try:
                loop.call_soon_threadsafe(_put_dropping_oldest, queue, event)
            except RuntimeError:  # the subscriber's loop has closed
                self.unsubscribe(queue)


def _put_dropping_oldest(queue: asyncio.Queue[Event], event: Event) -> None:
    if queue.full():
        queue.get_nowait()
    queue.put_nowait(event)

"""The worker: claim a chunk from Redis, render it, report the buffers; heartbeat meanwhile.

A render checks about every second whether its job is still to be rendered (cancel reaches it
within a couple of seconds) and touches its stream entry every few seconds so the service's
visibility timeout only fires for chunks nobody is working on. SIGTERM stops taking chunks;
the current one gets `shutdown_grace` seconds to finish, then it is handed back; the worker has
ended FAREWELL seconds later whatever Redis does (a report it could not deliver by then is lost,
and the service hands that chunk out again after its visibility timeout).
"""

from __future__ import annotations

import logging
import os
import queue
import socket
import threading
import time
import traceback
from collections import deque
from dataclasses import dataclass
from typing import Any

import redis

from fiiray import farm_protocol as fp
from fiiray._native import RenderCancelled
from fiiray.bundle_messages import relative_to_bundle
from fiiray.render import render_chunk
from fiiray.worker.redis_link import RedisLink
from fiiray.worker.scene_cache import SceneCache

log = logging.getLogger("fiiray.worker")

CHECK_JOB_EVERY = 1.0  # seconds between job-state checks during a render
TOUCH_ENTRY_EVERY = 5.0  # seconds between resets of the entry's idle time
REDIS_RETRY_SECONDS = 1.0
FAREWELL = 2.0  # after the grace: for the last reports and leaving the workers' list


@dataclass
class WorkerOptions:
    threads: int = 0
    heartbeat_interval: float = 5.0
    shutdown_grace: float = 10.0
    decline_pause: float = 1.0  # after declining a chunk, so others can take it first
    # Chunks rendered at once, each on all `threads`: while one chunk's last pixels finish or
    # its result is sent and the next claimed, the other keeps the cores busy.
    slots: int = 2


def new_worker_id() -> str:
    return f"{socket.gethostname()}-{os.getpid()}-{os.urandom(2).hex()}"


class Worker:
    def __init__(
        self, link: RedisLink, scenes: SceneCache, options: WorkerOptions, worker_id: str
    ) -> None:
        self.link = link
        self.scenes = scenes
        self.options = options
        self.worker_id = worker_id
        self.started_at = time.time()
        self._current: dict[int, fp.ChunkTask] = {}  # slot thread id -> its chunk
        self._finished: deque[tuple[float, float, int]] = deque()  # (start, end, pixel samples)
        self._stats_lock = threading.Lock()
        self._stopping = threading.Event()
        self._stop_deadline = float("inf")
        self._heartbeat_stop = threading.Event()
        self._slots_done = threading.Event()
        # Reports go out from a thread of their own, so the next chunk is claimed and rendered
        # while the last one's buffers travel (a bounded queue: at most two results waiting).
        self._outbox: queue.Queue[fp.ChunkReport] = queue.Queue(maxsize=2)

    @property
    def redis(self) -> redis.Redis:
        # Looked up at each call: the link replaces its client when the farm's Redis moves.
        return self.link.client

    # --- control --------------------------------------------------------------------------
    def request_stop(self, grace: float | None = None) -> None:
        """Take no more chunks; give the current one `grace` seconds, then hand it back."""
        grace = self.options.shutdown_grace if grace is None else grace
        deadline = time.monotonic() + grace
        if self._stopping.is_set():
            deadline = time.monotonic()  # asked twice: hand back now
        self._stop_deadline = min(self._stop_deadline, deadline)
        self._stopping.set()

    def _grace_over(self) -> bool:
        return self._stopping.is_set() and time.monotonic() >= self._stop_deadline

    # --- heartbeat ------------------------------------------------------------------------
    def heartbeat(self) -> None:
        with self._stats_lock:
            tasks = list(self._current.values())
        task = tasks[0] if tasks else None
        pipe = self.redis.pipeline(transaction=False)
        pipe.sadd(fp.WORKERS_SET, self.worker_id)
        pipe.hset(
            fp.worker_key(self.worker_id),
            mapping={
                "host": socket.gethostname(),
                "cores": os.cpu_count() or 1,
                "threads": self.options.threads or os.cpu_count() or 1,
                "started_at": self.started_at,
                "last_seen": time.time(),
                "current_chunk": task.chunk_id if task else "",
                "current_job": task.job_id if task else "",
                "samples_per_second": self.samples_per_second(),
            },
        )
        pipe.execute()

    def _heartbeat_loop(self) -> None:
        while not self._heartbeat_stop.wait(self.options.heartbeat_interval):
            try:
                self.heartbeat()
                self.link.ok()
            except redis.RedisError as e:
                log.warning("heartbeat failed: %s", e)
                self.link.failed(e)

    def samples_per_second(self, window: float = 10.0) -> float:
        """Pixel samples per second over the chunks finished in the last `window` seconds."""
        now = time.monotonic()
        with self._stats_lock:
            while self._finished and self._finished[0][1] < now - window:
                self._finished.popleft()
            if not self._finished:
                return 0.0
            start = min(s for s, _, _ in self._finished)
            return sum(n for _, _, n in self._finished) / max(now - start, 1e-9)

    # --- main loop ------------------------------------------------------------------------
    def run(self) -> None:
        try:
            self._ensure_group()
            self.heartbeat()
        except redis.RedisError as e:  # the loops below retry (and find a moved Redis)
            log.warning("Redis not reachable at start: %s; retrying", e)
            self.link.failed(e)
        beat = threading.Thread(target=self._heartbeat_loop, name="heartbeat", daemon=True)
        beat.start()
        sender = threading.Thread(target=self._send_loop, name="reports", daemon=True)
        sender.start()
        # Daemon threads, joined until the grace and the farewell are over: a slot blocked on an
        # unreachable Redis must not keep the process from ending.
        slots = [
            threading.Thread(target=self._slot_loop, name=f"slot{i}", daemon=True)
            for i in range(max(1, self.options.slots))
        ]
        try:
            for slot in slots:
                slot.start()
            self._join_in_time(slots)
        finally:
            self._slots_done.set()
            self._join_in_time([sender])
            self._heartbeat_stop.set()
            leave = threading.Thread(target=self._leave, name="leave", daemon=True)
            leave.start()
            self._join_in_time([beat, leave])

    def _join_in_time(self, threads: list[threading.Thread]) -> None:
        """Join `threads`; once stopping, give up FAREWELL seconds after the grace is over."""
        for thread in threads:
            while thread.is_alive():
                thread.join(0.1)
                if self._stopping.is_set() and time.monotonic() >= self._stop_deadline + FAREWELL:
                    if thread.is_alive():
                        log.warning("%s still waits for Redis: leaving it", thread.name)
                    return

    def _leave(self) -> None:
        # Off the workers' list at once rather than after the service's worker timeout.
        try:
            pipe = self.redis.pipeline(transaction=False)
            pipe.srem(fp.WORKERS_SET, self.worker_id)
            pipe.delete(fp.worker_key(self.worker_id))
            pipe.execute()
        except redis.RedisError:
            pass

    def _slot_loop(self) -> None:
        while not self._stopping.is_set():
            try:
                self.step(block_ms=1000)
                self.link.ok()
            except redis.RedisError as e:
                log.warning("Redis error: %s; retrying", e)
                self.link.failed(e)
                self._stopping.wait(REDIS_RETRY_SECONDS)

    def _ensure_group(self) -> None:
        try:
            self.redis.xgroup_create(fp.CHUNK_STREAM, fp.CHUNK_GROUP, id="0", mkstream=True)
        except redis.ResponseError as e:
            if "BUSYGROUP" not in str(e):
                raise

    def step(self, block_ms: int = 0) -> bool:
        """Claim and handle at most one chunk; True if one was handled."""
        answer = self.redis.xreadgroup(
            fp.CHUNK_GROUP,
            self.worker_id,
            {fp.CHUNK_STREAM: ">"},
            count=1,
            block=block_ms or None,
        )
        if not answer or not answer[0][1]:
            return False
        entry_id, fields = answer[0][1][0]
        entry_id = entry_id.decode()
        task = fp.ChunkTask.from_fields(fields)
        report = self.handle(task, entry_id)
        self._post(report)
        if report.type == fp.REPORT_DECLINED:
            self._stopping.wait(self.options.decline_pause)
        return True

    def _job_state(self, job_id: str) -> str:
        state = self.redis.hget(fp.job_key(job_id), "state")
        return state.decode() if state else "deleted"

    def handle(self, task: fp.ChunkTask, entry_id: str) -> fp.ChunkReport:
        def report(kind: str, error: str = "", buffers: bytes = b"", seconds: float = 0.0):
            return fp.ChunkReport(
                kind,
                task.chunk_id,
                task.job_id,
                task.attempt,
                entry_id,
                self.worker_id,
                error=error,
                seconds=seconds,
                buffers=buffers,
            )

        if self.worker_id in task.exclude:
            return report(fp.REPORT_DECLINED)
        if self._job_state(task.job_id) not in fp.JOB_STATES_TO_RENDER:
            return report(fp.REPORT_ABORTED)
        slot = threading.get_ident()
        with self._stats_lock:
            self._current[slot] = task
        start = time.monotonic()
        try:
            scene = self.scenes.get(task.scene_id)
            buffers = render_chunk(
                scene,
                task.settings,
                rect=task.rect,
                samples=task.samples,
                threads=self.options.threads,
                progress=self._progress_check(task, entry_id),
            )
        except RenderCancelled:
            kind = fp.REPORT_HANDED_BACK if self._stopping.is_set() else fp.REPORT_ABORTED
            return report(kind, seconds=time.monotonic() - start)
        except Exception as e:  # any failure is the chunk's: report it, keep serving
            # The traceback, with this machine's paths, stays in the worker's log; the farm's
            # users see the message with paths relative to the bundle.
            log.warning("chunk %s failed", task.chunk_id, exc_info=True)
            text = "".join(traceback.format_exception_only(e)).strip()
            error = relative_to_bundle(text, self.scenes.files_folder(task.scene_id))
            return report(fp.REPORT_FAILED, error=error, seconds=time.monotonic() - start)
        finally:
            with self._stats_lock:
                del self._current[slot]
        end = time.monotonic()
        seconds = end - start
        x0, y0, x1, y1 = task.rect
        with self._stats_lock:
            self._finished.append((start, end, (x1 - x0) * (y1 - y0) * task.samples[1]))
        return report(fp.REPORT_DONE, buffers=fp.encode_buffers(buffers), seconds=seconds)

    def _progress_check(self, task: fp.ChunkTask, entry_id: str) -> Any:
        last_check = last_touch = time.monotonic()

        def progress(fraction: float) -> bool:
            nonlocal last_check, last_touch
            now = time.monotonic()
            if self._stopping.is_set() and now >= self._stop_deadline:
                return False
            try:
                if now - last_check >= CHECK_JOB_EVERY:
                    last_check = now
                    if self._job_state(task.job_id) not in fp.JOB_STATES_TO_RENDER:
                        return False
                if now - last_touch >= TOUCH_ENTRY_EVERY:
                    last_touch = now
                    self.redis.xclaim(
                        fp.CHUNK_STREAM, fp.CHUNK_GROUP, self.worker_id, 0, [entry_id], justid=True
                    )
            except redis.RedisError as e:
                log.warning("cannot reach Redis during a render: %s", e)
                self.link.failed(e)
            return True

        return progress

    def _post(self, report: fp.ChunkReport) -> None:
        # The queue is full while Redis is away: wait for room, but not beyond the grace.
        while True:
            try:
                self._outbox.put(report, timeout=0.1)
                return
            except queue.Full:
                if self._grace_over():
                    log.warning("report for %s not sent: Redis unreachable", report.chunk_id)
                    return

    def _send_loop(self) -> None:
        while True:
            try:
                report = self._outbox.get(timeout=0.1)
            except queue.Empty:
                if self._slots_done.is_set():
                    return
                continue
            self._send(report)

    def _send(self, report: fp.ChunkReport) -> None:
        """Deliver the report; a finished render is worth retrying for until Redis is back, or
        until the grace of a stop is over."""
        while True:
            try:
                self.redis.xadd(fp.REPORT_STREAM, report.to_fields())
                self.link.ok()
                return
            except redis.RedisError as e:
                self.link.failed(e)
                if self._grace_over():
                    log.warning(
                        "report for %s not sent, Redis unreachable: %s; the farm hands the "
                        "chunk out again after its visibility timeout",
                        report.chunk_id,
                        e,
                    )
                    return
                log.warning("cannot send report for %s: %s; retrying", report.chunk_id, e)
                time.sleep(REDIS_RETRY_SECONDS)

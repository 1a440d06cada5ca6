"""A real farm for end-to-end tests: `fiiray serve` and `fiiray worker` processes around a Redis
the test started, and an HTTP client. Timeouts are shortened through the service's settings."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import httpx
import numpy as np

import fiiray
from fiiray.service.redis_server import free_port
from fiiray.submit import zip_folder

REPO = Path(__file__).resolve().parents[1]
SCENES = REPO / "scenes"
TOKEN = "test-token-0123456789"
FAST_TIMEOUTS = {
    "FIIRAY_WORKER_TIMEOUT": "3",
    "FIIRAY_VISIBILITY_TIMEOUT": "30",
    "FIIRAY_STARTUP_GRACE": "1",
    "FIIRAY_CHECKPOINT_INTERVAL": "0.2",
}


def error_message(response: httpx.Response) -> str:
    """The message of an error answer: a 422's (the document's HTTPValidationError) joins its
    errors' messages, every other error's is its detail (ErrorMessage)."""
    detail = response.json()["detail"]
    if isinstance(detail, list):
        return "; ".join(error["msg"] for error in detail)
    return detail


@contextmanager
def served_farm(tmp_path: Path, redis_url: str, **env: str) -> Iterator[FarmHarness]:
    """A harness whose `fiiray serve` is running (with `env` set), closed afterwards."""
    harness = FarmHarness(tmp_path, redis_url, **env)
    try:
        harness.start_service()
        yield harness
    finally:
        harness.close()


class FarmHarness:
    def __init__(self, tmp_path: Path, redis_url: str, **settings: str) -> None:
        self.tmp_path = tmp_path
        self.redis_url = redis_url
        self.data = tmp_path / "data"
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.env = {
            **os.environ,
            "FIIRAY_API_TOKEN": TOKEN,
            **FAST_TIMEOUTS,
            **settings,
        }
        self.env.pop("FIIRAY_REDIS_URL", None)
        self.service: subprocess.Popen[bytes] | None = None
        self.workers: list[subprocess.Popen[bytes]] = []
        self.client = httpx.Client(
            base_url=self.url, headers={"Authorization": f"Bearer {TOKEN}"}, timeout=60
        )

    # --- processes ----------------------------------------------------------------------------
    def start_service(
        self,
        timeout: float = 60.0,
        *,
        embedded_redis: bool = False,
        workers: int = 0,
        host: str = "",
    ) -> None:
        """`fiiray serve` on the test's Redis, or with `embedded_redis` on the one it starts."""
        log = open(self.tmp_path / "service.log", "ab")  # noqa: SIM115 - lives with the process
        redis_args = [] if embedded_redis else ["--redis", self.redis_url]
        host_args = ["--host", host] if host else []
        self.service = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "fiiray.cli",
                "serve",
                "--port",
                str(self.port),
                *host_args,
                "--data",
                str(self.data),
                *redis_args,
                "--workers",
                str(workers),
            ],
            env=self.env,
            stdout=log,
            stderr=subprocess.STDOUT,
        )
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.service.poll() is not None:
                raise RuntimeError(f"the service exited:\n{self.service_log()}")
            try:
                if self.client.get("/api/v1/jobs").status_code == 200:
                    return
            except httpx.HTTPError:
                pass
            time.sleep(0.1)
        raise RuntimeError(f"the service did not answer in {timeout} s:\n{self.service_log()}")

    def embedded_redis_port(self) -> int:
        """The port of the Redis that the last `start_service(embedded_redis=True)` printed."""
        ports = re.findall(r"Redis: redis://[^ ]*:(\d+)/0", self.service_log())
        assert ports, self.service_log()
        return int(ports[-1])

    def service_log(self) -> str:
        path = self.tmp_path / "service.log"
        return path.read_text(errors="replace") if path.exists() else ""

    def kill_service(self) -> None:
        assert self.service is not None
        self.service.kill()
        self.service.wait()

    def start_worker(
        self,
        threads: int = 1,
        *,
        ask_api_for_redis: bool = False,
        grace: float = 10.0,
        launcher: tuple[str, ...] = (),
    ) -> subprocess.Popen[bytes]:
        """A `fiiray worker` process; `launcher` runs it through another command (e.g. `ip netns
        exec NS`, to put it on a network host of its own)."""
        n = len(self.workers)
        redis_args = [] if ask_api_for_redis else ["--redis", self.redis_url]
        log = open(self.tmp_path / f"worker{n}.log", "ab")  # noqa: SIM115
        worker = subprocess.Popen(
            [
                *launcher,
                sys.executable,
                "-m",
                "fiiray.cli",
                "worker",
                "--api",
                self.url,
                *redis_args,
                "--shutdown-grace",
                str(grace),
                "--threads",
                str(threads),
                "--heartbeat",
                "0.3",
                "--cache",
                str(self.tmp_path / f"cache{n}"),
            ],
            env=self.env,
            stdout=log,
            stderr=subprocess.STDOUT,
        )
        self.workers.append(worker)
        return worker

    def close(self) -> None:
        for p in [*self.workers, self.service]:
            if p is not None and p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in [*self.workers, self.service]:
            if p is not None:
                try:
                    p.wait(timeout=15)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
        self.client.close()

    # --- API ----------------------------------------------------------------------------------
    def upload(self, scene_dir: Path) -> str:
        files = {"file": (f"{scene_dir.name}.zip", zip_folder(scene_dir))}
        r = self.client.post("/api/v1/scenes", files=files)
        assert r.status_code in (200, 201), r.text
        return r.json()["id"]

    def submit(self, scene_id: str, **body: Any) -> dict[str, Any]:
        r = self.client.post("/api/v1/jobs", json={"scene_id": scene_id, **body})
        assert r.status_code == 201, r.text
        return r.json()

    def job(self, job_id: str) -> dict[str, Any]:
        r = self.client.get(f"/api/v1/jobs/{job_id}")
        assert r.status_code == 200, r.text
        return r.json()

    def wait(self, job_id: str, states: tuple[str, ...] = ("finished",), timeout: float = 90):
        deadline = time.monotonic() + timeout
        job = self.job(job_id)
        while job["state"] not in states:
            if job["state"] in ("finished", "failed", "cancelled"):
                raise AssertionError(f"job ended {job['state']}: {job['error']}")
            if time.monotonic() > deadline:
                raise AssertionError(f"job still {job['state']} after {timeout} s: {job}")
            time.sleep(0.1)
            job = self.job(job_id)
        return job

    def wait_for(self, condition: Any, timeout: float = 30, what: str = "condition") -> Any:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            value = condition()
            if value:
                return value
            time.sleep(0.05)
        raise AssertionError(f"timed out waiting for {what}")

    def image(self, job_id: str) -> np.ndarray:
        r = self.client.get(f"/api/v1/jobs/{job_id}/image.exr")
        assert r.status_code == 200, r.text
        path = self.tmp_path / f"{job_id}.exr"
        path.write_bytes(r.content)
        return fiiray.read_image(path)


def reference_image(scene_file: Path, job: dict[str, Any]) -> np.ndarray:
    """`fiiray render` of the job's scene with the job's settings, in this process. Metropolis
    chains belong to their pass, so a pssmlt job is compared with its passes added up."""
    settings = {k: v for k, v in job["settings"].items() if k != "threads"}
    scene = fiiray.load_scene(scene_file)
    if settings["integrator"] != "pssmlt":
        return fiiray.render_chunk(scene, settings).image()
    spp, step = settings["spp"], job["samples_per_chunk"]
    passes = [
        fiiray.render_chunk(scene, settings, samples=(first, min(step, spp - first)))
        for first in range(0, spp, step)
    ]
    total = passes[0]
    for p in passes[1:]:
        total = total.accumulate(p)
    return total.image()

"""A local farm for the farm benchmarks: `fiiray serve` as a child process, and its client."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import httpx

from fiiray.service.redis_server import free_port
from fiiray.submit import zip_folder

TOKEN = "bench-token"


class LocalFarm:
    """`fiiray serve --workers N` on a free port with its embedded Redis, data under `data`."""

    def __init__(self, data: Path, workers: int, **settings: str) -> None:
        shutil.rmtree(data, ignore_errors=True)  # every run starts from an empty farm
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        env = {**os.environ, "FIIRAY_API_TOKEN": TOKEN, **settings}
        env.pop("FIIRAY_REDIS_URL", None)
        self.log = open(data.parent / f"{data.name}.log", "wb")  # noqa: SIM115
        self.process = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "fiiray.cli",
                "serve",
                "--port",
                str(self.port),
                "--data",
                str(data),
                "--workers",
                str(workers),
            ],
            env=env,
            stdout=self.log,
            stderr=subprocess.STDOUT,
        )
        self.client = httpx.Client(
            base_url=self.url, headers={"Authorization": f"Bearer {TOKEN}"}, timeout=120
        )
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(f"fiiray serve exited; see {self.log.name}")
            try:
                self.client.get("/api/v1/jobs")
                break
            except httpx.HTTPError:
                time.sleep(0.1)
        else:
            raise RuntimeError("fiiray serve did not answer within 60 s")

    def redis_url(self) -> str:
        return self.client.get("/api/v1/farm").json()["redis_url"]

    def wait_for_workers(self, count: int, timeout: float = 60) -> None:
        deadline = time.monotonic() + timeout
        while len(self.client.get("/api/v1/workers").json()) < count:
            if time.monotonic() > deadline:
                raise RuntimeError(f"fewer than {count} workers registered in {timeout} s")
            time.sleep(0.1)

    def upload(self, folder: Path) -> str:
        r = self.client.post(
            "/api/v1/scenes", files={"file": (f"{folder.name}.zip", zip_folder(folder))}
        )
        r.raise_for_status()
        return r.json()["id"]

    def submit(self, body: dict[str, Any]) -> dict[str, Any]:
        r = self.client.post("/api/v1/jobs", json=body)
        r.raise_for_status()
        return r.json()

    def wait(self, job_id: str, poll: float = 0.02) -> dict[str, Any]:
        while True:
            job = self.client.get(f"/api/v1/jobs/{job_id}").json()
            if job["state"] in ("finished", "failed", "cancelled"):
                if job["state"] != "finished":
                    raise RuntimeError(f"job {job_id} {job['state']}: {job['error']}")
                return job
            time.sleep(poll)

    def close(self) -> None:
        self.client.close()
        self.process.send_signal(signal.SIGINT)
        try:
            self.process.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        self.log.close()

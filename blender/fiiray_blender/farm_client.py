"""A fiiRay farm seen through its REST API (docs: the farm's /docs page): upload a scene
folder, submit a job, follow it, fetch its image, cancel it. Standard library only."""

from __future__ import annotations

import io
import json
import time
import urllib.error
import urllib.request
import uuid
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

FINAL_STATES = ("finished", "failed", "cancelled")


class FarmError(RuntimeError):
    pass


def zip_folder(folder: Path) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as z:
        for path in sorted(folder.rglob("*")):
            if path.is_file():
                z.write(path, path.relative_to(folder).as_posix())
    return buffer.getvalue()


class FarmClient:
    def __init__(self, server: str, token: str, timeout: float = 300) -> None:
        self.server, self.token, self.timeout = server.rstrip("/"), token, timeout

    def _request(
        self, method: str, path: str, body: bytes | None = None, content_type: str = ""
    ) -> bytes:
        request = urllib.request.Request(self.server + path, data=body, method=method)
        if self.token:
            request.add_header("Authorization", f"Bearer {self.token}")
        if content_type:
            request.add_header("Content-Type", content_type)
        try:
            with urllib.request.urlopen(request, timeout=self.timeout) as response:
                return response.read()
        except urllib.error.HTTPError as e:
            raise FarmError(f"{method} {path}: {e.code} {_detail(e.read())}") from None
        except (urllib.error.URLError, OSError) as e:
            raise FarmError(f"cannot reach the farm at {self.server}: {e}") from None

    def _json(self, method: str, path: str, payload: dict[str, Any] | None = None) -> Any:
        body = json.dumps(payload).encode() if payload is not None else None
        return json.loads(self._request(method, path, body, "application/json" if body else ""))

    def upload(self, folder: Path, filename: str) -> str:
        """Upload the folder as a zip bundle; returns the scene id."""
        boundary = uuid.uuid4().hex
        body = (
            (
                f"--{boundary}\r\n"
                f'Content-Disposition: form-data; name="file"; filename="{filename}"\r\n'
                f"Content-Type: application/zip\r\n\r\n"
            ).encode()
            + zip_folder(folder)
            + f"\r\n--{boundary}--\r\n".encode()
        )
        reply = json.loads(
            self._request(
                "POST", "/api/v1/scenes", body, f"multipart/form-data; boundary={boundary}"
            )
        )
        return reply["id"]

    def submit(self, scene_id: str, name: str, spp: int | None) -> dict[str, Any]:
        payload: dict[str, Any] = {"scene_id": scene_id, "name": name}
        if spp:
            payload["stop"] = {"spp": spp}
        return self._json("POST", "/api/v1/jobs", payload)

    def job(self, job_id: str) -> dict[str, Any]:
        return self._json("GET", f"/api/v1/jobs/{job_id}")

    def image(self, job_id: str, extension: str = "exr") -> bytes:
        return self._request("GET", f"/api/v1/jobs/{job_id}/image.{extension}")

    def cancel(self, job_id: str) -> None:
        self._json("POST", f"/api/v1/jobs/{job_id}/cancel")

    def follow(
        self,
        job_id: str,
        progress: Callable[[dict[str, Any]], None],
        cancelled: Callable[[], bool],
        poll_seconds: float = 0.5,
    ) -> dict[str, Any]:
        """Poll until the job ends; cancels it on the farm when cancelled() turns true."""
        job = self.job(job_id)
        while job["state"] not in FINAL_STATES:
            if cancelled():
                self.cancel(job_id)
                raise FarmError("cancelled: the farm job was cancelled too")
            time.sleep(poll_seconds)
            job = self.job(job_id)
            progress(job)
        if job["state"] != "finished":
            raise FarmError(f"farm job {job_id} {job['state']}: {job.get('error') or ''}")
        return job


def _detail(body: bytes) -> str:
    try:
        detail = json.loads(body).get("detail")
    except ValueError:
        return body.decode(errors="replace")[:500]
    if isinstance(detail, list):
        return "; ".join(f"{'.'.join(map(str, d.get('loc', [])))}: {d.get('msg')}" for d in detail)
    return str(detail)

"""The few API calls a worker makes: which Redis to use, and scene bundles."""

from __future__ import annotations

from pathlib import Path

import httpx


class ApiError(RuntimeError):
    pass


class ApiClient:
    def __init__(self, base_url: str, token: str, timeout: float = 60.0) -> None:
        self.base_url = base_url.rstrip("/")
        self._client = httpx.Client(
            base_url=self.base_url,
            headers={"Authorization": f"Bearer {token}"},
            timeout=timeout,
        )

    def _check(self, response: httpx.Response) -> httpx.Response:
        if response.status_code >= 400:
            try:
                detail = response.json().get("detail", response.text)
            except ValueError:
                detail = response.text
            raise ApiError(
                f"{response.request.method} {response.request.url}: {response.status_code} {detail}"
            )
        return response

    def redis_url(self) -> str:
        # A short timeout: asked again while Redis is away, when the service may be away too.
        response = self._client.get("/api/v1/farm", timeout=10.0)
        return self._check(response).json()["redis_url"]

    def download_bundle(self, scene_id: str, dest: Path) -> None:
        with self._client.stream("GET", f"/api/v1/scenes/{scene_id}/bundle") as response:
            if response.status_code >= 400:
                response.read()
            self._check(response)
            with open(dest, "wb") as out:
                for block in response.iter_bytes(1 << 20):
                    out.write(block)

    def close(self) -> None:
        self._client.close()

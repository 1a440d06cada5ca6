"""The app in process (FastAPI's TestClient) on a real Redis, for tests that need no processes:
a client with the given settings and the admin token, and the Cornell box uploaded."""

from __future__ import annotations

from pathlib import Path

from farm_harness import SCENES, zip_folder
from fastapi.testclient import TestClient

from fiiray.service.app import create_app
from fiiray.service.settings import ServiceSettings

TOKEN = "in-process-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}


def client_for(tmp_path: Path, redis_url: str, **settings: object) -> TestClient:
    s = ServiceSettings(data_dir=tmp_path / "data", api_token=TOKEN, **settings)
    return TestClient(create_app(s, redis_url))


def upload(client: TestClient) -> str:
    files = {"file": ("cornell.zip", zip_folder(SCENES / "cornell-box"))}
    r = client.post("/api/v1/scenes", files=files, headers=AUTH)
    assert r.status_code in (200, 201), r.text
    return r.json()["id"]

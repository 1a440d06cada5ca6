"""API keys with roles, and who owns a job: each role against each endpoint, keys made, listed
and revoked with `fiiray keys`, the farm's token as the admin's key, and keys kept hashed.

In process (FastAPI's TestClient) against a real Redis, one farm for the module; reads need a
key here (FIIRAY_PUBLIC_READ=false), so that the read role is tested too."""

from __future__ import annotations

import hashlib
import io
import stat
import zipfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx
import pytest
from farm_harness import SCENES, zip_folder
from fastapi.testclient import TestClient

from fiiray.cli import main
from fiiray.service.app import create_app
from fiiray.service.job import JobSpec
from fiiray.service.keys import KeyStore, Role
from fiiray.service.openapi import openapi_document
from fiiray.service.redis_server import RedisServer
from fiiray.service.settings import ServiceSettings

TOKEN = "the-farms-admin-token"
SMALL_JOB = {"width": 16, "height": 16, "stop": {"spp": 1 << 16}}


@dataclass
class Farm:
    client: TestClient
    data: Path
    scene_id: str
    # role -> the Authorization header of a key of that role ("admin": the farm's token)
    headers: dict[Role, dict[str, str]]
    # A second submit key, whose jobs the first one may not touch.
    bob: dict[str, str]

    def submit(self, headers: dict[str, str], **options: Any) -> dict[str, Any]:
        body = {"scene_id": self.scene_id, **SMALL_JOB, **options}
        r = self.client.post("/api/v1/jobs", json=body, headers=headers)
        assert r.status_code == 201, r.text
        return r.json()

    def job(self, job_id: str) -> dict[str, Any] | None:
        r = self.client.get(f"/api/v1/jobs/{job_id}", headers=self.headers[Role.ADMIN])
        return r.json() if r.status_code == 200 else None

    def job_ids(self) -> set[str]:
        return {j["id"] for j in self.client.get("/api/v1/jobs", headers=self.admin).json()}

    def scene_ids(self) -> set[str]:
        return {s["id"] for s in self.client.get("/api/v1/scenes", headers=self.admin).json()}

    @property
    def admin(self) -> dict[str, str]:
        return self.headers[Role.ADMIN]


def bearer(key: str) -> dict[str, str]:
    return {"Authorization": f"Bearer {key}"}


@pytest.fixture(scope="module")
def farm(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Farm]:
    folder = tmp_path_factory.mktemp("roles")
    server = RedisServer(folder / "redis")
    server.start()
    settings = ServiceSettings(
        data_dir=folder / "data",
        api_token=TOKEN,
        public_read=False,
        max_active_jobs_per_key=1000,
        max_active_jobs=1000,
    )
    keys = KeyStore(settings.keys_file())
    headers = {Role.ADMIN: bearer(TOKEN)}
    for role in (Role.SUBMIT, Role.READ, Role.WORKER):
        headers[role] = bearer(keys.create(f"{role}-key", role))
    bob = bearer(keys.create("bob", Role.SUBMIT))
    try:
        with TestClient(create_app(settings, server.url)) as client:
            files = {"file": ("cornell.zip", zip_folder(SCENES / "cornell-box"))}
            r = client.post("/api/v1/scenes", files=files, headers=headers[Role.ADMIN])
            assert r.status_code == 201, r.text
            yield Farm(client, settings.data_dir, r.json()["id"], headers, bob)
    finally:
        server.stop()


def unique_bundle(tag: str) -> bytes:
    """The Cornell box with a file of its own: a scene the farm has not stored yet."""
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w") as archive:
        with zipfile.ZipFile(io.BytesIO(zip_folder(SCENES / "cornell-box"))) as cornell:
            for name in cornell.namelist():
                archive.writestr(name, cornell.read(name))
        archive.writestr("note.txt", tag)
    return out.getvalue()


# --- one case per endpoint: make the request, and say what a refusal must leave unchanged ------
# A case gets the farm and the role's headers, and returns (response, check): check() asserts,
# after a refusal, that nothing changed.
Case = Callable[[Farm, Role], tuple[httpx.Response, Callable[[], None]]]


def _own_job(farm: Farm, role: Role) -> dict[str, Any]:
    # Roles that may steer jobs act on their own; the others on a submit key's job.
    may_submit = role in (Role.ADMIN, Role.SUBMIT)
    return farm.submit(farm.headers[role] if may_submit else farm.headers[Role.SUBMIT])


def _unchanged_job(farm: Farm, job: dict[str, Any]) -> Callable[[], None]:
    def check() -> None:
        now = farm.job(job["id"])
        assert now is not None and now["state"] == job["state"], now

    return check


def _nothing() -> None:
    """What a read leaves unchanged: everything, whoever sent it."""


def upload_scene(farm: Farm, role: Role) -> tuple[httpx.Response, Callable[[], None]]:
    before = farm.scene_ids()
    files = {"file": ("fresh.zip", unique_bundle(f"uploaded by {role}"))}
    r = farm.client.post("/api/v1/scenes", files=files, headers=farm.headers[role])

    def check() -> None:
        assert farm.scene_ids() == before

    return r, check


def _create_job(**options: Any) -> Case:
    def case(farm: Farm, role: Role) -> tuple[httpx.Response, Callable[[], None]]:
        before = farm.job_ids()
        body = {"scene_id": farm.scene_id, **SMALL_JOB, **options}
        r = farm.client.post("/api/v1/jobs", json=body, headers=farm.headers[role])

        def check() -> None:
            assert farm.job_ids() == before

        return r, check

    return case


def _job_action(action: str) -> Case:
    def case(farm: Farm, role: Role) -> tuple[httpx.Response, Callable[[], None]]:
        job = _own_job(farm, role)
        if action == "resume":
            r = farm.client.post(f"/api/v1/jobs/{job['id']}/pause", headers=farm.admin)
            job = r.json()
            assert job["state"] == "paused"
        r = farm.client.post(f"/api/v1/jobs/{job['id']}/{action}", headers=farm.headers[role])
        return r, _unchanged_job(farm, job)

    return case


def delete_job(farm: Farm, role: Role) -> tuple[httpx.Response, Callable[[], None]]:
    job = _own_job(farm, role)
    r = farm.client.delete(f"/api/v1/jobs/{job['id']}", headers=farm.headers[role])
    return r, _unchanged_job(farm, job)


def _get(path: str, **job_options: Any) -> Case:
    """A GET of `path`; {job_id} is a new job's, submitted with `job_options`."""

    def case(farm: Farm, role: Role) -> tuple[httpx.Response, Callable[[], None]]:
        job_id = ""
        if "{job_id}" in path:
            # A cancelled job: its event stream ends at once.
            job_id = farm.submit(farm.admin, **job_options)["id"]
            farm.client.post(f"/api/v1/jobs/{job_id}/cancel", headers=farm.admin)
        url = path.format(job_id=job_id, scene_id=farm.scene_id)
        return farm.client.get(url, headers=farm.headers[role]), _nothing

    return case


ANY_READER = {Role.ADMIN, Role.SUBMIT, Role.READ}
SUBMITTERS = {Role.ADMIN, Role.SUBMIT}
WORKERS = {Role.ADMIN, Role.WORKER}
# operation id -> (the request, the roles allowed). Also README's role table.
ENDPOINTS: dict[str, tuple[Case, set[Role]]] = {
    "upload_scene": (upload_scene, SUBMITTERS),
    "list_scenes": (_get("/api/v1/scenes"), ANY_READER),
    "get_scene": (_get("/api/v1/scenes/{scene_id}"), ANY_READER),
    "get_bundle": (_get("/api/v1/scenes/{scene_id}/bundle"), WORKERS),
    "create_job": (_create_job(), SUBMITTERS),
    "list_jobs": (_get("/api/v1/jobs"), ANY_READER),
    "get_job": (_get("/api/v1/jobs/{job_id}"), ANY_READER),
    "cancel_job": (_job_action("cancel"), SUBMITTERS),
    "pause_job": (_job_action("pause"), SUBMITTERS),
    "resume_job": (_job_action("resume"), SUBMITTERS),
    "delete_job": (delete_job, SUBMITTERS),
    "image_png": (_get("/api/v1/jobs/{job_id}/image.png"), ANY_READER),
    "image_exr": (_get("/api/v1/jobs/{job_id}/image.exr"), ANY_READER),
    "image_float": (_get("/api/v1/jobs/{job_id}/image.f32"), ANY_READER),
    "job_events": (_get("/api/v1/jobs/{job_id}/events"), ANY_READER),
    "list_workers": (_get("/api/v1/workers"), ANY_READER),
    "farm_info": (_get("/api/v1/farm"), WORKERS),
    "colour_views": (_get("/api/v1/colour/views"), ANY_READER),
    "colour_lut": (_get("/api/v1/colour/views/filmic/lut"), ANY_READER),
}
# (operation id, option) -> a request with that option; the roles allowed are the operation's.
# An option must not open an endpoint to more roles, nor close it to its own.
OPTIONS: dict[tuple[str, str], Case] = {
    ("create_job", "aovs"): _create_job(aovs=["albedo", "depth"]),
    ("create_job", "denoise"): _create_job(denoise=True),
    ("image_png", "view"): _get("/api/v1/jobs/{job_id}/image.png?view=aces&look=gamut-compress"),
    **{
        (operation_id, "denoised"): _get(
            f"/api/v1/jobs/{{job_id}}/{name}?denoised=true", denoise=True
        )
        for operation_id, name in (
            ("image_png", "image.png"),
            ("image_exr", "image.exr"),
            ("image_float", "image.f32"),
        )
    },
}
CASES: dict[str, tuple[Case, set[Role]]] = {
    **ENDPOINTS,
    **{f"{op}?{option}": (case, ENDPOINTS[op][1]) for (op, option), case in OPTIONS.items()},
}


@pytest.mark.parametrize("role", list(Role), ids=str)
@pytest.mark.parametrize("operation_id", list(CASES))
def test_each_role_against_each_endpoint(farm: Farm, operation_id: str, role: Role) -> None:
    case, allowed = CASES[operation_id]
    r, unchanged = case(farm, role)
    if role in allowed:
        assert r.status_code not in (401, 403), (operation_id, role, r.text)
        assert r.status_code < 400 or r.status_code == 404, (operation_id, role, r.text)
    else:
        assert r.status_code == 403, (operation_id, role, r.text)
        detail = r.json()["detail"]
        assert f"has role {role}" in detail and "needs role" in detail, detail
        unchanged()


@pytest.mark.parametrize("public_read", [True, False])
def test_the_document_states_each_endpoints_roles(public_read: bool) -> None:
    operations = {
        op["operationId"]: op
        for item in openapi_document(public_read)["paths"].values()
        for op in item.values()
    }
    assert set(operations) == set(ENDPOINTS)
    for operation_id, (_, allowed) in ENDPOINTS.items():
        operation = operations[operation_id]
        assert set(operation["x-required-role"]) == {str(r) for r in allowed}, operation_id
        assert "Required role: " in operation["description"], operation_id
        public = public_read and allowed == ANY_READER
        assert ("FIIRAY_PUBLIC_READ=true" in operation["description"]) == public, operation_id


def test_jobs_record_their_owner_and_only_it_or_an_admin_steers_them(farm: Farm) -> None:
    alice = farm.headers[Role.SUBMIT]
    job = farm.submit(farm.bob)
    assert job["owner"] == "bob"
    assert farm.job(job["id"])["owner"] == "bob"  # type: ignore[index]
    for action in ("pause", "cancel"):
        r = farm.client.post(f"/api/v1/jobs/{job['id']}/{action}", headers=alice)
        assert r.status_code == 403, r.text
        detail = r.json()["detail"]
        assert "'bob'" in detail and f"only its owner or an admin may {action}" in detail
        assert farm.job(job["id"])["state"] == "queued"  # type: ignore[index]
    r = farm.client.delete(f"/api/v1/jobs/{job['id']}", headers=alice)
    assert r.status_code == 403 and farm.job(job["id"]) is not None
    # Its owner may; so may an admin, on anyone's job.
    r = farm.client.post(f"/api/v1/jobs/{job['id']}/pause", headers=farm.bob)
    assert r.status_code == 200 and r.json()["state"] == "paused"
    r = farm.client.post(f"/api/v1/jobs/{job['id']}/resume", headers=alice)
    assert r.status_code == 403 and farm.job(job["id"])["state"] == "paused"  # type: ignore[index]
    r = farm.client.post(f"/api/v1/jobs/{job['id']}/cancel", headers=farm.admin)
    assert r.status_code == 200 and r.json()["state"] == "cancelled"
    assert farm.client.delete(f"/api/v1/jobs/{job['id']}", headers=farm.admin).status_code == 204
    # The farm's token is the admin's key, and its jobs are the admin's.
    assert farm.submit(farm.admin)["owner"] == "admin"


def test_keys_are_made_listed_and_revoked_with_the_cli(farm: Farm, capsys) -> None:
    data = ["keys", "--data", str(farm.data)]
    assert main([*data, "create", "--role", "submit", "--name", "carol"]) == 0
    key = capsys.readouterr().out.strip()
    assert key.startswith("fiiray_") and len(key) > 40
    assert main([*data, "list"]) == 0
    listing = capsys.readouterr().out
    assert "carol" in listing and "submit" in listing and key not in listing
    job = farm.submit(bearer(key))
    assert job["owner"] == "carol"
    # A name is one key's.
    assert main([*data, "create", "--role", "read", "--name", "carol"]) == 2
    assert "exists" in capsys.readouterr().err
    assert main([*data, "revoke", "carol"]) == 0
    # Refused from the next request on, by the running service.
    r = farm.client.get("/api/v1/jobs", headers=bearer(key))
    assert r.status_code == 401 and "revoked" in r.json()["detail"]
    r = farm.client.post(f"/api/v1/jobs/{job['id']}/cancel", headers=bearer(key))
    assert r.status_code == 401 and farm.job(job["id"])["state"] == "queued"  # type: ignore[index]
    assert main([*data, "revoke", "carol"]) == 2
    assert "no key named 'carol'" in capsys.readouterr().err
    with pytest.raises(SystemExit) as usage:
        main([*data, "create", "--role", "root", "--name", "x"])
    assert usage.value.code == 2 and "invalid choice: 'root'" in capsys.readouterr().err


def test_keys_are_stored_hashed_and_private(farm: Farm) -> None:
    store = KeyStore(farm.data / "api-keys.json")
    key = store.create("dave", Role.READ)
    stored = store.path.read_text()
    assert key not in stored and key[len("fiiray_") :] not in stored
    assert hashlib.sha256(key.encode()).hexdigest() in stored
    assert stat.S_IMODE(store.path.stat().st_mode) == 0o600
    for bad in ("", "admin", "a b", "x" * 65, "-lead", "tab\t"):
        with pytest.raises(ValueError, match="key name"):
            store.create(bad, Role.READ)


def test_public_reads_need_no_key(tmp_path: Path, redis_url: str) -> None:
    settings = ServiceSettings(data_dir=tmp_path / "data", api_token=TOKEN)
    worker_key = KeyStore(settings.keys_file()).create("w", Role.WORKER)
    with TestClient(create_app(settings, redis_url)) as client:
        for headers in ({}, bearer(worker_key)):
            assert client.get("/api/v1/jobs", headers=headers).status_code == 200
            assert client.get("/api/v1/workers", headers=headers).status_code == 200
        # What is not a read still needs its role.
        assert client.get("/api/v1/farm").status_code == 401
        r = client.post("/api/v1/jobs", json={"scene_id": "x"}, headers=bearer(worker_key))
        assert r.status_code == 403 and "has role worker" in r.json()["detail"]


def test_jobs_stored_before_keys_are_the_admins(farm: Farm) -> None:
    # A record written before jobs had owners loads as the token's job, which only admins steer.
    job_id = farm.submit(farm.headers[Role.SUBMIT])["id"]
    record = farm.client.app.state.farm.jobs[job_id].spec.to_record()
    assert record.pop("owner") == "submit-key"
    del record["from_scene"]
    spec = JobSpec.from_record(record)
    assert (spec.owner, spec.from_scene) == ("admin", ())

"""The committed OpenAPI document matches the app and is true of it, and the layers point one
way."""

from __future__ import annotations

import ast
import json
import re
from pathlib import Path
from typing import Any

import pytest
from jsonschema import Draft202012Validator
from openapi_spec_validator import validate

from fiiray.service.openapi import openapi_document

REPO = Path(__file__).resolve().parents[1]


def test_committed_openapi_matches_the_app():
    committed = json.loads((REPO / "docs" / "openapi.json").read_text())
    assert committed == openapi_document(), (
        "docs/openapi.json is stale: python -m fiiray.service.openapi > docs/openapi.json"
    )


def test_every_mutating_endpoint_requires_the_token():
    document = openapi_document()
    for path, operations in document["paths"].items():
        for method, operation in operations.items():
            if method in ("post", "put", "patch", "delete") or path.endswith("/bundle"):
                assert operation.get("security"), f"{method.upper()} {path} has no auth"


def _operations(document: dict[str, Any]) -> dict[str, dict[str, Any]]:
    return {op["operationId"]: op for item in document["paths"].values() for op in item.values()}


# What each endpoint answers besides success (401/403: the token check).
ERRORS = {
    "upload_scene": {400, 401, 403, 413, 415, 422},
    "list_scenes": set(),
    "get_scene": {404},
    "get_bundle": {401, 403, 404},
    "create_job": {400, 401, 403, 413, 422, 429},
    "list_jobs": set(),
    "get_job": {404},
    "cancel_job": {401, 403, 404, 409},
    "pause_job": {401, 403, 404, 409},
    "resume_job": {401, 403, 404, 409},
    "delete_job": {401, 403, 404},
    "image_png": {404, 422},
    "image_exr": {404},
    "image_float": {404},
    "job_events": {404},
    "list_workers": set(),
    "farm_info": {401, 403},
    "colour_views": set(),
    "colour_lut": {422},
}
READS = {"list_scenes", "get_scene", "list_jobs", "get_job", "image_png", "image_exr"}
READS |= {"image_float", "job_events", "list_workers", "colour_views", "colour_lut"}


@pytest.mark.parametrize("public_read", [True, False])
def test_the_document_validates_as_openapi_3_1(public_read):
    document = openapi_document(public_read)
    assert document["openapi"].startswith("3.1.")
    validate(document)
    # 3.2's, which 3.1 tools refuse or ignore (FastAPI writes it for event streams).
    assert "itemSchema" not in json.dumps(document)
    events = document["paths"]["/api/v1/jobs/{job_id}/events"]["get"]["responses"]["200"]
    event = events["content"]["text/event-stream"]["schema"]
    assert event["properties"]["event"]["enum"] == [
        "progress",
        "image",
        "cancelled",
        "failed",
        "finished",
    ]


def test_operation_ids_are_the_endpoint_names():
    assert set(_operations(openapi_document())) == set(ERRORS)
    for operation_id in _operations(openapi_document()):
        assert re.fullmatch(r"[a-z]+(_[a-z0-9]+)*", operation_id), operation_id
    assert "Body_upload_scene" in openapi_document()["components"]["schemas"]


def test_every_error_is_documented_with_its_body():
    for operation_id, operation in _operations(openapi_document()).items():
        documented = {int(code) for code in operation["responses"] if int(code) >= 400}
        assert ERRORS[operation_id] <= documented, operation_id
        for code in documented:
            content = operation["responses"][str(code)]["content"]
            # One error model: 422 FastAPI's array of {loc, msg, type}, every other {detail}.
            body = "HTTPValidationError" if code == 422 else "ErrorMessage"
            ref = {"$ref": f"#/components/schemas/{body}"}
            assert content == {"application/json": {"schema": ref}}, (operation_id, code)


@pytest.mark.parametrize("public_read", [True, False])
def test_reads_need_the_token_only_when_public_reads_are_off(public_read):
    for operation_id, operation in _operations(openapi_document(public_read)).items():
        optional = public_read and operation_id in READS
        expected = [{}, {"HTTPBearer": []}] if optional else [{"HTTPBearer": []}]
        assert operation["security"] == expected, operation_id
        assert ("401" in operation["responses"]) != optional, operation_id
        assert ("403" in operation["responses"]) != optional, operation_id


@pytest.mark.parametrize(
    ("path", "media_type"),
    [
        ("/api/v1/jobs/{job_id}/image.png", "image/png"),
        ("/api/v1/jobs/{job_id}/image.exr", "image/x-exr"),
        ("/api/v1/jobs/{job_id}/image.f32", "application/octet-stream"),
        ("/api/v1/scenes/{scene_id}/bundle", "application/octet-stream"),
        ("/api/v1/colour/views/{view}/lut", "application/octet-stream"),
    ],
)
def test_files_are_described_as_binary(path, media_type):
    # Without a schema, generated clients drop the body (openapi-python-client returns None).
    content = openapi_document()["paths"][path]["get"]["responses"]["200"]["content"]
    assert content == {media_type: {"schema": {"type": "string", "format": "binary"}}}


def test_the_schema_itself_refuses_max_depth_zero():
    schema = openapi_document()["components"]["schemas"]["JobCreate"]["properties"]["max_depth"]
    validator = Draft202012Validator(schema)
    assert not validator.is_valid(0)
    for allowed in (None, -1, 1, 1024):
        assert validator.is_valid(allowed), allowed
    for refused in (-2, 1025):
        assert not validator.is_valid(refused), refused


def _imports(folder: Path, skip: tuple[str, ...] = ()) -> set[str]:
    names: set[str] = set()
    for path in folder.rglob("*.py"):
        if path.name in skip:
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names.update(a.name for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module:
                names.add(node.module)
    return names


def test_service_and_worker_do_not_import_each_other():
    assert not {n for n in _imports(REPO / "service") if n.startswith("fiiray.worker")}
    assert not {n for n in _imports(REPO / "worker") if n.startswith("fiiray.service")}
    # The core library knows neither; only the command line registers their commands.
    core = _imports(REPO / "python" / "fiiray", skip=("cli.py",))
    assert not {n for n in core if n.startswith(("fiiray.service", "fiiray.worker"))}


def test_the_viewer_offers_every_integrator():
    from html.parser import HTMLParser

    from fiiray.settings import INTEGRATORS

    class Options(HTMLParser):
        def __init__(self) -> None:
            super().__init__()
            self.inside, self.values = False, []

        def handle_starttag(self, tag, attrs):
            a = dict(attrs)
            if tag == "select":
                self.inside = a.get("id") == "integrator"
            elif tag == "option" and self.inside and a.get("value"):
                self.values.append(a["value"])

    parser = Options()
    parser.feed((REPO / "web" / "index.html").read_text())
    assert tuple(parser.values) == INTEGRATORS

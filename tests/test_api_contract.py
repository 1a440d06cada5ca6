"""The committed OpenAPI document matches the app, and the layers point one way."""

from __future__ import annotations

import ast
import json
from pathlib import Path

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

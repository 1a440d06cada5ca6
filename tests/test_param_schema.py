"""The parameter schema the native core declares: its exported form, the consistency of every
declaration, the factories honouring it, and docs/scene-format.md's tables generated from it."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from fiiray import _native
from fiiray.schema import ParamSpec, TypeSchema, parameter_schema
from fiiray.schema_docs import regenerate

DOC = Path(__file__).resolve().parents[1] / "docs" / "scene-format.md"
KINDS = {
    "number",
    "integer",
    "colour",
    "vector",
    "bool",
    "enum",
    "material_reference",
}


def test_docs_parameter_tables_match_the_schema() -> None:
    text = DOC.read_text(encoding="utf-8")
    assert regenerate(text) == text, (
        "the parameter tables of docs/scene-format.md differ from the native schema; "
        "regenerate them with: python -m fiiray.schema_docs docs/scene-format.md"
    )


def test_regenerating_needs_the_markers() -> None:
    with pytest.raises(ValueError, match="schema:material:begin"):
        regenerate("# a document without generated tables\n")


def test_exported_schema_is_plain_json_data() -> None:
    exported = _native.parameter_schema()
    text = json.dumps(exported, allow_nan=False)  # unbounded ends are None, never inf
    assert {entry["category"] for entry in json.loads(text)} >= {"material", "camera"}


def _within(param: ParamSpec, value: float) -> bool:
    low = -math.inf if param.low is None else param.low
    high = math.inf if param.high is None else param.high
    return math.isfinite(value) and low <= value <= high


@pytest.mark.parametrize("schema", parameter_schema(), ids=lambda t: f"{t.category}-{t.type}")
def test_every_declaration_is_consistent(schema: TypeSchema) -> None:
    assert schema.doc and schema.type
    assert len({p.name for p in schema.params}) == len(schema.params), "names repeat"
    assert len(set(schema.xml_names)) == len(schema.params), "file element names repeat"
    for param in schema.params:
        assert param.kind in KINDS and param.doc, param
        if param.required or param.default_doc:
            assert param.default is None, param
        elif param.kind in ("number", "colour"):
            values = param.default if param.kind == "colour" else (param.default,)
            assert all(_within(param, v) for v in values), param


def _required_values(schema: TypeSchema) -> dict[str, Any]:
    values = {"vector": (0.0, 0.0, 1.0), "material_reference": 0}
    params = {p.name: values[p.kind] for p in schema.params if p.required}
    if "lookAt" in params:
        params.update(lookAt=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0))
    return params


def _make(schema: TypeSchema, params: dict[str, Any]) -> None:
    builder = _native.SceneBuilder()
    if schema.category == "material":
        builder.add_material("diffuse", {})
        builder.add_material(schema.type, params)
    elif schema.category == "light":
        builder.add_light(schema.type, params)
    elif schema.category == "environment":
        builder.set_environment_sky(params)
    elif schema.category == "texture":
        pixels = np.zeros((2, 2, 3), np.float32) if schema.type == "image" else None
        builder.add_texture(schema.type, params, pixels)
    else:
        builder.set_camera(schema.type, params)


@pytest.mark.parametrize("schema", parameter_schema(), ids=lambda t: f"{t.category}-{t.type}")
def test_factories_take_exactly_the_declared_parameters(schema: TypeSchema) -> None:
    required = _required_values(schema)
    _make(schema, required)  # everything else has a default
    with pytest.raises(ValueError) as error:
        _make(schema, {**required, "bogus": 1.0})
    names = ", ".join(p.name for p in schema.params)
    assert f"unknown parameter 'bogus'; known parameters: {names}" in str(error.value)
    for name in required:
        with pytest.raises(ValueError, match=f"'{name}' is required"):
            _make(schema, {k: v for k, v in required.items() if k != name})

"""The parameter schema the native core declares: every material and camera type, with each
parameter's name, kind, default, range and one-line doc.

The native implementations own it (each declares its parameters beside its code); this module
gives typed access to ``fiiray._native.parameter_schema()``, which returns plain data::

    [{"category": "material", "type": "glass", "doc": "...",
      "params": [{"name": "ior", "xml_name": "ior", "kind": "number", "doc": "...",
                  "default": 1.5, "default_doc": "", "required": False,
                  "low": 1.0, "high": 10.0, "choices": [], "texturable": False}, ...]}, ...]

``kind`` is one of "number", "integer", "colour" (r, g, b), "vector" (x, y, z),
"bool", "enum" (one of ``choices``) or "material_reference"; ``low``/``high`` bound numbers and
each component of colours and vectors, inclusive, None where unbounded (values must be finite);
``default`` is None when the parameter is required or derived (``default_doc`` says how);
``xml_name`` is the scene file's element for the parameter; ``texturable`` numbers and colours
may also be given by a texture.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

from fiiray import _native

__all__ = ["ParamSpec", "TypeSchema", "parameter_schema", "types_of"]


@dataclass(frozen=True)
class ParamSpec:
    name: str  # as the native builder's dictionaries name it
    xml_name: str  # the element scene files write
    kind: str
    doc: str
    default: Any
    default_doc: str
    required: bool
    low: float | None
    high: float | None
    choices: tuple[str, ...]
    texturable: bool


@dataclass(frozen=True)
class TypeSchema:
    category: str
    type: str
    doc: str
    params: tuple[ParamSpec, ...]

    @property
    def xml_names(self) -> tuple[str, ...]:
        return tuple(param.xml_name for param in self.params)

    def by_xml_name(self, element: str) -> ParamSpec | None:
        return next((param for param in self.params if param.xml_name == element), None)


@functools.cache
def parameter_schema() -> tuple[TypeSchema, ...]:
    """Every type of every category, in the order the native registry lists them."""
    return tuple(
        TypeSchema(
            category=entry["category"],
            type=entry["type"],
            doc=entry["doc"],
            params=tuple(
                ParamSpec(**{**param, "choices": tuple(param["choices"])})
                for param in entry["params"]
            ),
        )
        for entry in _native.parameter_schema()
    )


def types_of(category: str) -> dict[str, TypeSchema]:
    """The types of one category ("material", "camera", ...) by name, in registry order."""
    return {t.type: t for t in parameter_schema() if t.category == category}

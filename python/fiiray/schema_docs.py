"""Generate the parameter tables of docs/scene-format.md from the native parameter schema.

Each category's tables sit between ``<!-- schema:CATEGORY:begin -->`` and
``<!-- schema:CATEGORY:end -->``; everything else in the document is left alone. Run
``python -m fiiray.schema_docs docs/scene-format.md`` after changing a declaration (``--check``
only reports whether the tables are current); tests/test_schema_docs.py fails while they differ.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from fiiray.schema import ParamSpec, TypeSchema, parameter_schema

__all__ = ["main", "regenerate", "tables"]

_NOTE = (
    "<!-- generated from the native parameter schema by `python -m fiiray.schema_docs`; "
    "edit the declarations beside the implementations, not this table -->"
)


def _begin(category: str) -> str:
    return f"<!-- schema:{category}:begin -->"


def _end(category: str) -> str:
    return f"<!-- schema:{category}:end -->"


def _number(value: float) -> str:
    """``0.001``, ``50``, and powers of ten far from 1 as ``10^7`` / ``10^−6``."""
    if value != 0 and not 1e-3 <= abs(value) < 1e5:
        exponent = round(math.log10(abs(value)))
        if math.isclose(abs(value), 10.0**exponent, rel_tol=1e-6):
            return ("−" if value < 0 else "") + f"10^{exponent}".replace("-", "−")
    return f"{value:g}"


def _bounds(param: ParamSpec) -> str:
    """`` in [0, 1]``, `` ≥ 0``, or nothing for an unbounded value."""
    if param.low is not None and param.high is not None:
        return f" in [{_number(param.low)}, {_number(param.high)}]"
    if param.low is not None:
        return f" ≥ {_number(param.low)}"
    if param.high is not None:
        return f" ≤ {_number(param.high)}"
    return ""


def _value(param: ParamSpec) -> str:
    textured = ", or `texture=`" if param.texturable else ""
    if param.kind == "number":
        return "number" + _bounds(param) + textured
    if param.kind == "colour":
        bounds = _bounds(param)
        return "`r=` `g=` `b=`" + (f", each{bounds}" if bounds else "") + textured
    if param.kind == "vector":
        return "`x=` `y=` `z=`"
    if param.kind == "bool":
        return "`true` or `false`"
    if param.kind == "material_reference":
        return "a material's name"
    if param.kind == "enum":
        return " or ".join(f"`{c}`" for c in param.choices)
    raise ValueError(f"no docs format for {param.kind} parameters ({param.name}); add one")


def _default(param: ParamSpec) -> str:
    if param.required:
        return "required"
    if param.default_doc:
        return param.default_doc
    if isinstance(param.default, str):
        return f"`{param.default}`"
    if isinstance(param.default, bool):
        return f"`{str(param.default).lower()}`"
    if isinstance(param.default, str):
        return f"`{param.default}`"
    if isinstance(param.default, tuple):
        if len(set(param.default)) == 1:
            return _number(param.default[0])
        return "(" + ", ".join(_number(c) for c in param.default) + ")"
    return _number(param.default)


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def _table(schema: TypeSchema) -> str:
    heading = f"**`{schema.type}`**: {_cell(schema.doc)}."
    if not schema.params:
        return f"{heading} It takes no parameters."
    rows = [
        heading,
        "",
        "| element | value | default | meaning |",
        "|---|---|---|---|",
    ]
    rows += [
        f"| `{p.xml_name}` | {_cell(_value(p))} | {_cell(_default(p))} | {_cell(p.doc)} |"
        for p in schema.params
    ]
    return "\n".join(rows)


def tables(category: str) -> str:
    """The markdown of every type of ``category``, one table each."""
    types = [t for t in parameter_schema() if t.category == category]
    return "\n\n".join(_table(t) for t in types)


def regenerate(text: str) -> str:
    """``text`` with the tables between each category's markers generated afresh."""
    for category in dict.fromkeys(t.category for t in parameter_schema()):
        begin, end = _begin(category), _end(category)
        start, stop = text.find(begin), text.find(end)
        if start < 0 or stop < start:
            raise ValueError(
                f"the document has no {begin} ... {end} section for the {category} types; "
                "add the two markers where their tables belong"
            )
        generated = f"{begin}\n{_NOTE}\n\n{tables(category)}\n\n"
        text = text[:start] + generated + text[stop:]
    return text


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m fiiray.schema_docs", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("path", nargs="?", default="docs/scene-format.md", type=Path)
    parser.add_argument(
        "--check", action="store_true", help="only report whether the tables are current"
    )
    args = parser.parse_args(argv)
    text = args.path.read_text(encoding="utf-8")
    updated = regenerate(text)
    if updated == text:
        print(f"{args.path}: the parameter tables are current")
        return 0
    if args.check:
        print(f"{args.path}: the parameter tables differ from the native schema", file=sys.stderr)
        return 1
    args.path.write_text(updated, encoding="utf-8")
    print(f"{args.path}: parameter tables regenerated")
    return 0


if __name__ == "__main__":
    sys.exit(main())

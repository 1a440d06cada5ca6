"""A Mitsuba plugin element (``<bsdf type="diffuse">``) with its properties, read one by one.

Like Mitsuba, which refuses a property no plugin queried, :meth:`Plugin.finish` refuses every
property the mapping did not read: a misspelt or unsupported parameter is an error naming it,
never silently dropped.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np

from fiiray.errors import did_you_mean
from fiiray.mitsuba import values
from fiiray.mitsuba.xml_reader import PLUGIN_TAGS, Node

__all__ = ["PROPERTY_TAGS", "Plugin"]

PROPERTY_TAGS = (
    "float",
    "integer",
    "boolean",
    "string",
    "rgb",
    "srgb",
    "spectrum",
    "point",
    "vector",
    "transform",
)
# The plugins a plugin may nest: all but the scene itself and spectrum plugins.
CHILD_PLUGIN_TAGS = tuple(tag for tag in PLUGIN_TAGS if tag not in ("scene", "spectrum_plugin"))


class Plugin:
    """The plugin ``node``; ``resolve`` turns a ``<ref id>`` into the node it names."""

    def __init__(self, node: Node, resolve: Callable[[Node], Node]) -> None:
        self.node = node
        self.kind = node.tag
        self.type = node.attrib.get("type", "")
        self.properties: dict[str, Node] = {}
        self.children: list[Node] = []  # unnamed nested plugins, refs resolved
        self.used: set[str] = set()
        for name in node.attrib:
            if name not in ("type", "id", "name"):
                raise node.error(
                    f"unknown attribute '{name}' on <{node.tag}>; it takes type, id and name"
                )
        for child in node.children:
            name = child.attrib.get("name")
            if child.tag in PROPERTY_TAGS or (name is not None and child.tag != "shape"):
                if name is None:
                    raise child.error(f'<{child.tag}> needs name="..." (the parameter it sets)')
                if name in self.properties:
                    first = self.properties[name]
                    raise child.error(
                        f"the property '{name}' is given twice (first on line {first.line}); "
                        "keep one"
                    )
                self.properties[name] = child
            elif child.tag == "ref":
                self.children.append(resolve(child))
            elif child.tag in CHILD_PLUGIN_TAGS:
                self.children.append(child)
            else:
                known = (*PROPERTY_TAGS, *CHILD_PLUGIN_TAGS, "ref")
                hint = did_you_mean(child.tag, known, form="<{}>")
                raise child.error(
                    f"unknown element <{child.tag}> in {node.describe()}; {hint}Mitsuba scene "
                    f"elements are: {', '.join(known)}"
                )
        self.resolve = resolve

    def describe(self) -> str:
        return f"the Mitsuba {self.type} {self.kind}"

    # ---- properties --------------------------------------------------------------------

    def take(self, name: str, tags: Iterable[str] | None = None) -> Node | None:
        node = self.properties.get(name)
        if node is None:
            return None
        self.used.add(name)
        if node.tag == "ref":
            node = self.resolve(node)
        if tags is not None:
            tags = tuple(tags)
            if node.tag not in tags:
                raise node.error(
                    f"'{name}' of {self.describe()} is a <{node.tag}>; give it as "
                    + " or ".join(f"<{tag}>" for tag in tags)
                )
        return node

    def has(self, name: str) -> bool:
        return name in self.properties

    def float(self, name: str, default: float) -> float:
        node = self.take(name, ("float", "integer"))
        if node is None:
            return default
        values.check_attributes(node, ("name", "value"))
        return values.number(node, values.attribute(node, "value"), f"'{name}'")

    def integer(self, name: str, default: int) -> int:
        node = self.take(name, ("integer",))
        return default if node is None else values.integer(node)

    def boolean(self, name: str, default: bool) -> bool:
        node = self.take(name, ("boolean",))
        return default if node is None else values.boolean(node)

    def string(self, name: str, default: str | None = None) -> str | None:
        node = self.take(name, ("string",))
        if node is None:
            return default
        values.check_attributes(node, ("name", "value"))
        return values.attribute(node, "value")

    def choice(self, name: str, default: str, choices: Iterable[str]) -> str:
        choices = tuple(choices)
        node = self.properties.get(name)
        value = self.string(name, default)
        assert value is not None
        if value not in choices:
            hint = did_you_mean(value, choices)
            raise (node or self.node).error(
                f"'{value}' is not a {name} fiiRay imports for {self.describe()}; {hint}"
                f"use one of: {', '.join(choices)}"
            )
        return value

    def point(self, name: str, default: tuple[float, float, float] | None) -> tuple[float, ...]:
        node = self.take(name, ("point", "vector"))
        if node is None:
            if default is None:
                raise self.node.error(f'{self.describe()} needs <point name="{name}" .../>')
            return default
        return values.point(node)

    def transform(self, name: str) -> np.ndarray:
        node = self.take(name, ("transform",))
        return np.eye(4) if node is None else values.transform(node)

    def property_node(self, name: str) -> Node | None:
        return self.properties.get(name)

    def ignore(self, *names: str) -> None:
        """Properties that do not change the image fiiRay renders (e.g. a film's pixel format)."""
        self.used.update(names)

    # ---- nested plugins ----------------------------------------------------------------

    def nested(self, tag: str) -> list[Node]:
        """The nested plugins of kind ``tag`` in written order, named or not, refs resolved."""
        found = []
        for child in self.node.children:
            name = child.attrib.get("name")
            target = self.resolve(child) if child.tag == "ref" else child
            if target.tag != tag:
                continue
            if name is not None:
                self.used.add(name)
            found.append(target)
        return found

    def finish(self, reads: Iterable[str] = ()) -> None:
        """Refuse every property that was not read (``reads``: what this mapping reads)."""
        for name, node in self.properties.items():
            if name in self.used:
                continue
            reads = tuple(reads)
            hint = did_you_mean(name, reads)
            listed = ", ".join(reads) if reads else "none"
            raise node.error(
                f"'{name}' is not a parameter of {self.describe()} that fiiRay imports; {hint}"
                f"it reads: {listed}"
            )

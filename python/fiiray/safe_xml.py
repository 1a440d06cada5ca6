"""Safe XML reading with line numbers, shared by the scene loader and the .msh reader.

defusedxml refuses entity declarations (billion laughs) and external entities/DTDs, so a scene
file cannot make us expand gigabytes or read other files. ElementTree drops line numbers, which
our error messages need, so a small tree is built here from the parser's events instead.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from xml.etree.ElementTree import ParseError
from xml.parsers import expat

from defusedxml import DefusedXmlException, DTDForbidden, EntitiesForbidden
from defusedxml.ElementTree import DefusedXMLParser

from fiiray.errors import SceneError

__all__ = ["XmlElement", "parse_xml_file"]


@dataclass(eq=False)
class XmlElement:
    """One element: tag, attributes, direct text, children and the line its start tag is on."""

    tag: str
    attrib: dict[str, str]
    line: int | None
    parent: XmlElement | None = None
    children: list[XmlElement] = field(default_factory=list)
    _text: list[str] = field(default_factory=list, repr=False)

    @property
    def text(self) -> str:
        """The element's own character data (children's text excluded), unstripped."""
        return "".join(self._text)

    def iter_children(self, tag: str) -> Iterator[XmlElement]:
        return (child for child in self.children if child.tag == tag)

    def child(self, tag: str) -> XmlElement | None:
        return next(self.iter_children(tag), None)

    def display_name(self) -> str | None:
        """The element's name: its name attribute, or a <name> child as version 1 writes it."""
        if "name" in self.attrib:
            return self.attrib["name"]
        named = self.child("name")
        return named.text.strip() if named is not None else None

    def describe(self) -> str:
        """``<mat name="red">`` or ``<pos>``: how error messages show the element."""
        name = self.display_name()
        return f'<{self.tag} name="{name}">' if name is not None else f"<{self.tag}>"

    def where(self) -> str:
        """Location for messages: ``line 14, <ior> in <mat name="red">``.

        An unnamed element is qualified by its nearest named ancestor (or its parent), which is
        what a reader needs to find it among many alike (every <mat> has an <ior>).
        """
        text = self.describe()
        if self.display_name() is None and self.parent is not None:
            context: XmlElement | None = self.parent
            while context is not None and context.display_name() is None:
                context = context.parent
            text += f" in {(context or self.parent).describe()}"
        return f"line {self.line}, {text}" if self.line is not None else text


class _TreeTarget:
    """Parser target that builds XmlElements, stamping each with the parser's current line."""

    def __init__(self) -> None:
        self.parser: DefusedXMLParser | None = None
        self.root: XmlElement | None = None
        self._stack: list[XmlElement] = []

    def current_line(self) -> int | None:
        expat_parser = getattr(self.parser, "parser", None)
        return getattr(expat_parser, "CurrentLineNumber", None)

    def start(self, tag: str, attrib: dict[str, str]) -> None:
        parent = self._stack[-1] if self._stack else None
        element = XmlElement(tag, dict(attrib), self.current_line(), parent)
        if parent is None:
            self.root = element
        else:
            parent.children.append(element)
        self._stack.append(element)

    def end(self, tag: str) -> None:
        self._stack.pop()

    def data(self, text: str) -> None:
        if self._stack:
            self._stack[-1]._text.append(text)

    def close(self) -> XmlElement | None:
        return self.root


def parse_xml_file(path: str | os.PathLike[str]) -> XmlElement:
    """Parse ``path`` safely; every failure is a SceneError naming the file and line."""
    try:
        data = Path(path).read_bytes()
    except OSError as error:
        raise SceneError(
            f"cannot read the file ({error.strerror or error}); check that the path is right "
            "and the file is readable",
            file=path,
        ) from error
    target = _TreeTarget()
    parser = DefusedXMLParser(target=target, forbid_dtd=False)
    target.parser = parser
    try:
        parser.feed(data)
        root = parser.close()
    except ParseError as error:
        line, column = getattr(error, "position", (None, None))
        reason = expat.ErrorString(error.code) if getattr(error, "code", None) else str(error)
        raise SceneError(
            f"malformed XML: {reason}; fix the markup there (an unclosed, misspelt or "
            "mismatched tag, or an unescaped '&' or '<' in text, is the usual cause)",
            file=path,
            location=f"line {line}, column {column + 1}" if line is not None else None,
        ) from error
    except EntitiesForbidden as error:
        raise SceneError(
            f"the file declares the XML entity '{error.name}'; entities are not allowed "
            "(they can expand without bound or read other files): remove the <!DOCTYPE ...> "
            "block and write the values out",
            file=path,
            location=_line_text(target),
        ) from error
    except (DTDForbidden, DefusedXmlException) as error:
        raise SceneError(
            f"the file refers to an external resource ({type(error).__name__}); remove the "
            "<!DOCTYPE ...> block: scene files must be self-contained",
            file=path,
            location=_line_text(target),
        ) from error
    except (LookupError, ValueError) as error:
        # An unknown or multi-byte encoding named in the XML declaration ends up here.
        raise SceneError(
            f"cannot decode the file ({error}); save it as UTF-8 with "
            '<?xml version="1.0" encoding="utf-8"?>',
            file=path,
            location=_line_text(target),
        ) from error
    if root is None:  # expat reports an empty document itself; this is only a safety net
        raise SceneError("the file has no XML element", file=path)
    return root


def _line_text(target: _TreeTarget) -> str | None:
    line = target.current_line()
    return f"line {line}" if line is not None else None

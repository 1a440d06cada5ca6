"""Read a Mitsuba 3 scene file into a tree of :class:`Node`: includes inlined, ``<default>``
and ``$name`` substituted, ``<path>`` search folders applied, every element stamped with its
file and line.

What the reader does, as Mitsuba's own parser does it:

- ``<default name="spp" value="64"/>`` defines ``$spp`` unless it is already defined (by the
  caller's parameters — Mitsuba's ``-D spp=16`` — or an earlier ``<default>``); defaults take
  effect where they appear, in document order, included files inlined at their ``<include>``.
- ``$name`` in any attribute value is replaced by the parameter's value; an undefined one is an
  error.
- ``<path value="..."/>`` adds a folder (relative to the file it appears in) to the front of the
  search list that file names are looked up in; the scene file's own folder is always on it.
- ``<include filename="..."/>`` reads another ``<scene>`` file found on the search list and
  inlines its children; includes may nest (up to 16 deep), but not in a loop.

Confinement: every ``<path>`` folder and every file found must lie inside the root folder
(:mod:`fiiray.scene_paths`): the scene file's folder unless the caller gives one.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from fiiray.errors import SceneError, did_you_mean
from fiiray.safe_xml import XmlElement, parse_xml_file
from fiiray.scene_paths import PathProblem, inside_root, relative_parts

__all__ = ["MAX_INCLUDE_DEPTH", "Node", "read_mitsuba_file"]

MAX_INCLUDE_DEPTH = 16
SUPPORTED_MAJOR_VERSIONS = ("2", "3")
_PARAMETER = re.compile(r"\$([A-Za-z_][A-Za-z0-9_]*)")
# Elements that describe objects (plugins); the rest are properties or directives.
PLUGIN_TAGS = (
    "scene",
    "shape",
    "bsdf",
    "texture",
    "emitter",
    "sensor",
    "film",
    "rfilter",
    "sampler",
    "integrator",
    "medium",
    "phase",
    "volume",
    "spectrum_plugin",
)


@dataclass(eq=False)
class Node:
    """One element after reading: attributes substituted, children with includes inlined."""

    tag: str
    attrib: dict[str, str]
    file: str
    line: int | None
    children: list[Node] = field(default_factory=list)
    parent: Node | None = None
    folder: Path | None = None  # the folder of the file the element is in

    def describe(self) -> str:
        shown = " ".join(
            f'{key}="{self.attrib[key]}"' for key in ("type", "name", "id") if key in self.attrib
        )
        return f"<{self.tag} {shown}>" if shown else f"<{self.tag}>"

    def where(self) -> str:
        text = self.describe()
        unnamed = "name" not in self.attrib and "id" not in self.attrib
        if unnamed and self.parent is not None and self.parent.tag != "scene":
            text += f" in {self.parent.describe()}"
        return f"line {self.line}, {text}" if self.line is not None else text

    def error(self, message: str) -> SceneError:
        return SceneError(message, file=self.file, location=self.where())

    def iter(self) -> Iterator[Node]:
        """This node and every node below it, depth first in document order."""
        stack = [self]
        while stack:
            node = stack.pop()
            yield node
            stack.extend(reversed(node.children))


def find_on_search_path(
    raw: str, element: Node, what: str, search: list[Path], root_folder: Path, base: Path
) -> tuple[Path, Path]:
    """(path to open, resolved path) of the file name `raw` that `element` gives, looked up in
    each folder of `search` in turn and confined to `root_folder`; `base` is the folder a
    relative name is first understood in."""
    try:
        parts = relative_parts(raw, what, base)
        tried = []
        for folder in search:
            candidate = folder.joinpath(*parts)
            tried.append(candidate)
            if candidate.exists():
                resolved = inside_root(candidate, root_folder, raw, what)
                if not resolved.is_file():
                    raise PathProblem(f"'{raw}' is not a file; name a {what}")
                return candidate, resolved
    except PathProblem as problem:
        raise element.error(str(problem)) from None
    except OSError as error:
        raise element.error(f"cannot open '{raw}': {error}") from None
    looked = ", ".join(os.fspath(path) for path in tried)
    raise element.error(
        f"{what} '{raw}' not found (looked for {looked}); check the name: file names are "
        "looked up in the folders of <path> elements, then in the scene file's folder"
    )


class _Reader:
    def __init__(self, scene_path: Path, root_folder: Path, parameters: Mapping[str, str]) -> None:
        self.root_folder = root_folder
        self.parameters: dict[str, str] = {str(k): str(v) for k, v in parameters.items()}
        self.search: list[Path] = [scene_path.parent]
        self.files: list[str] = []
        self.including: list[Path] = []

    # ---- the file search list ---------------------------------------------------------

    def find(self, raw: str, element: Node, what: str) -> tuple[Path, Path]:
        """(path to open, resolved path) of a file name, looked up along the search list."""
        base = element.folder or self.search[-1]
        return find_on_search_path(raw, element, what, self.search, self.root_folder, base)

    def add_search_folder(self, node: Node) -> None:
        raw = self.required(node, "value")
        folder = node.folder or self.search[-1]
        try:
            candidate = folder.joinpath(*relative_parts(raw, "search folder", folder))
            resolved = inside_root(candidate, self.root_folder, raw, "search folder")
        except PathProblem as problem:
            raise node.error(str(problem)) from None
        if not resolved.is_dir():
            raise node.error(f"<path> folder '{raw}' does not exist (looked for {candidate})")
        self.search.insert(0, candidate)

    # ---- elements ----------------------------------------------------------------------

    def required(self, node: Node, name: str) -> str:
        if name not in node.attrib:
            raise node.error(f'<{node.tag}> needs the attribute {name}="..."; add it')
        return node.attrib[name]

    def substitute(self, element: XmlElement, file: str) -> dict[str, str]:
        attrib: dict[str, str] = {}
        for key, value in element.attrib.items():

            def replace(match: re.Match[str], key: str = key, value: str = value) -> str:
                name = match.group(1)
                if name in self.parameters:
                    return self.parameters[name]
                hint = did_you_mean(name, self.parameters, form="'${}'")
                raise SceneError(
                    f'{key}="{value}" uses the parameter ${name}, which is not defined; '
                    f'{hint}define it with <default name="{name}" value="..."/> before this '
                    "line, or pass it (parameters={" + f"'{name}': ...}})",
                    file=file,
                    location=f"line {element.line}, <{element.tag}>",
                )

            attrib[key] = _PARAMETER.sub(replace, value)
        return attrib

    def read_children(
        self, element: XmlElement, parent: Node, file: str, folder: Path, depth: int
    ) -> None:
        for child in element.children:
            if child.text.strip() and child.tag not in ("spectrum",):
                raise SceneError(
                    f"unexpected text {child.text.strip()[:40]!r} in <{child.tag}>; Mitsuba "
                    'elements take their values in attributes (value="...")',
                    file=file,
                    location=f"line {child.line}, <{child.tag}>",
                )
            node = Node(child.tag, self.substitute(child, file), file, child.line, parent=parent)
            node.folder = folder
            if child.tag == "default":
                self.default(node, child)
            elif child.tag == "path":
                self.no_children(node, child)
                self.add_search_folder(node)
            elif child.tag == "include":
                self.no_children(node, child)
                self.include(node, parent, depth)
            else:
                parent.children.append(node)
                self.read_children(child, node, file, folder, depth)

    def no_children(self, node: Node, element: XmlElement) -> None:
        if element.children:
            raise node.error(f"<{node.tag}> takes no child elements; remove them")

    def default(self, node: Node, element: XmlElement) -> None:
        self.no_children(node, element)
        extra = set(node.attrib) - {"name", "value"}
        if extra:
            raise node.error(
                f"unknown attribute '{sorted(extra)[0]}' on <default>; it takes name and value"
            )
        name = self.required(node, "name")
        value = self.required(node, "value")
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
            raise node.error(f"'{name}' is not a parameter name (letters, digits and _)")
        self.parameters.setdefault(name, value)

    def include(self, node: Node, parent: Node, depth: int) -> None:
        raw = self.required(node, "filename")
        if depth >= MAX_INCLUDE_DEPTH:
            raise node.error(
                f"includes nest more than {MAX_INCLUDE_DEPTH} deep; flatten the scene's files"
            )
        candidate, resolved = self.find(raw, node, "included file")
        if resolved in self.including:
            chain = " -> ".join(path.name for path in [*self.including, resolved])
            raise node.error(f"<include> loop ({chain}); a file cannot include itself")
        document = parse_xml_file(candidate)
        file = os.fspath(candidate)
        if document.tag != "scene":
            raise SceneError(
                f'an included file must have the root <scene version="3.0.0">, not '
                f"<{document.tag}>",
                file=file,
                location=f"line {document.line}",
            )
        check_version(document, file)
        self.files.append(file)
        self.including.append(resolved)
        try:
            self.read_children(document, parent, file, candidate.parent, depth + 1)
        finally:
            self.including.pop()


def check_version(document: XmlElement, file: str) -> str:
    version = document.attrib.get("version")
    location = f"line {document.line}, <scene>"
    if version is None:
        raise SceneError(
            'the Mitsuba <scene> has no version; add version="3.0.0"', file=file, location=location
        )
    major = version.split(".")[0]
    if major not in SUPPORTED_MAJOR_VERSIONS:
        raise SceneError(
            f"Mitsuba scene version '{version}' is not supported; fiiRay reads Mitsuba 2 and 3 "
            "files (version 2.x or 3.x): convert older files with Mitsuba 3's upgrade tool",
            file=file,
            location=location,
        )
    return version


@dataclass
class MitsubaDocument:
    root: Node
    version: str
    files: list[str]
    search: list[Path]  # where file names are looked up, first folder first


def read_mitsuba_file(
    path: Path, document: XmlElement, root_folder: Path, parameters: Mapping[str, str]
) -> MitsubaDocument:
    """The scene file ``path`` (already parsed as ``document``) read into a Node tree."""
    file = os.fspath(path)
    version = check_version(document, file)
    reader = _Reader(path, root_folder, parameters)
    extra = set(document.attrib) - {"version"}
    if extra:
        raise SceneError(
            f"unknown attribute '{sorted(extra)[0]}' on <scene>; it takes version",
            file=file,
            location=f"line {document.line}, <scene>",
        )
    root = Node("scene", dict(document.attrib), file, document.line, folder=path.parent)
    reader.read_children(document, root, file, path.parent, 0)
    return MitsubaDocument(root, version, reader.files, reader.search)

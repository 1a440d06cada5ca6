"""The fiiRay scene file being written: small helpers over ElementTree for its value forms."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np


def number(value: float) -> str:
    """The shortest text that reads back as the same float32 (what fiiRay stores)."""
    return str(np.float32(value))


def vector(parent: ET.Element, tag: str, xyz: Sequence[float]) -> ET.Element:
    return ET.SubElement(parent, tag, x=number(xyz[0]), y=number(xyz[1]), z=number(xyz[2]))


def color(parent: ET.Element, tag: str, rgb: Sequence[float]) -> ET.Element:
    return ET.SubElement(parent, tag, r=number(rgb[0]), g=number(rgb[1]), b=number(rgb[2]))


def text(parent: ET.Element, tag: str, value: object) -> ET.Element:
    element = ET.SubElement(parent, tag)
    element.text = number(value) if isinstance(value, float) else str(value)
    return element


def matrix(parent: ET.Element, rows: Iterable[Iterable[float]]) -> ET.Element:
    return ET.SubElement(parent, "matrix", values=" ".join(number(v) for row in rows for v in row))


class SceneDocument:
    """The <scene> element with one child per section, created when first used."""

    ORDER = ("renderSettings", "environment", "camera", "lights", "textures", "materials")

    def __init__(self) -> None:
        self.root = ET.Element("scene", version="2")
        self._sections: dict[str, ET.Element] = {}
        self.meshes: list[ET.Element] = []
        self.objects = ET.Element("objects")

    def section(self, tag: str) -> ET.Element:
        if tag not in self._sections:
            self._sections[tag] = ET.Element(tag)
        return self._sections[tag]

    def has(self, tag: str) -> bool:
        return tag in self._sections

    def write(self, path: Path) -> None:
        root = ET.Element("scene", self.root.attrib)
        for tag in self.ORDER:
            if tag in self._sections:
                root.append(self._sections[tag])
        root.extend(self.meshes)
        root.append(self.objects)
        ET.indent(root)
        ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)

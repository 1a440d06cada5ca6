"""Property values of Mitsuba scene files: numbers, booleans, strings, colours, spectra,
points and vectors, and ``<transform>`` (every operation: translate, rotate, scale, matrix,
lookat), each read from its :class:`~fiiray.mitsuba.xml_reader.Node` with errors naming it.

Transforms compose as Mitsuba composes them: each operation is applied after the ones above
it, so ``<rotate/><translate/>`` first rotates and then translates (M = T · R).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from fiiray.mitsuba.spectra import emitter_spectrum_to_rgb, spectrum_to_rgb
from fiiray.mitsuba.xml_reader import Node

__all__ = [
    "Color",
    "boolean",
    "color",
    "number",
    "numbers",
    "point",
    "srgb_to_linear",
    "transform",
]

Color = tuple[float, float, float]
_SPLIT = re.compile(r"[,\s]+")
_TRANSFORM_OPS = ("translate", "rotate", "scale", "matrix", "lookat")


def number(node: Node, text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise node.error(f"{what} is '{text}', not a number") from None
    if not math.isfinite(value):
        raise node.error(f"{what} is {text}; it must be a finite number")
    return value


def numbers(node: Node, text: str, what: str) -> list[float]:
    parts = [part for part in _SPLIT.split(text.strip()) if part]
    if not parts:
        raise node.error(f"{what} is empty; write the numbers")
    return [number(node, part, what) for part in parts]


def attribute(node: Node, name: str) -> str:
    if name not in node.attrib:
        raise node.error(f'<{node.tag}> needs {name}="..."; add it')
    return node.attrib[name]


def check_attributes(node: Node, allowed: tuple[str, ...]) -> None:
    for name in node.attrib:
        if name not in allowed:
            raise node.error(
                f"unknown attribute '{name}' on <{node.tag}>; allowed: {', '.join(allowed)}"
            )
    if node.children:
        raise node.error(f"<{node.tag}> takes no child elements; remove them")


def boolean(node: Node) -> bool:
    check_attributes(node, ("name", "value"))
    text = attribute(node, "value").strip().lower()
    if text in ("true", "1"):
        return True
    if text in ("false", "0"):
        return False
    raise node.error(f'value="{node.attrib["value"]}" is not a boolean; write true or false')


def integer(node: Node) -> int:
    check_attributes(node, ("name", "value"))
    text = attribute(node, "value").strip()
    try:
        return int(text)
    except ValueError:
        raise node.error(f'value="{text}" is not a whole number') from None


def srgb_to_linear(value: np.ndarray) -> np.ndarray:
    """The sRGB transfer function's inverse (IEC 61966-2-1)."""
    v = np.asarray(value, dtype=np.float64)
    return np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)


def _three(node: Node, values: list[float], what: str) -> Color:
    if len(values) == 1:
        return (values[0], values[0], values[0])
    if len(values) != 3:
        raise node.error(f"{what} has {len(values)} numbers; give 1 (grey) or 3 (r, g, b)")
    return (values[0], values[1], values[2])


def color(node: Node, *, emitter: bool) -> Color:
    """An ``<rgb>``, ``<srgb>`` or ``<spectrum>`` as linear RGB, as Mitsuba's RGB variants
    read it (see fiiray.mitsuba.spectra); ``emitter`` says whether it is an emitter's."""
    if node.tag == "rgb":
        check_attributes(node, ("name", "value"))
        return _three(node, numbers(node, attribute(node, "value"), "value"), "<rgb> value")
    if node.tag == "srgb":
        # Mitsuba 0.6's <srgb>: sRGB-encoded values in [0, 1] or #rrggbb, decoded to linear.
        check_attributes(node, ("name", "value"))
        text = attribute(node, "value").strip()
        if re.fullmatch(r"#[0-9a-fA-F]{6}", text):
            encoded = [int(text[i : i + 2], 16) / 255.0 for i in (1, 3, 5)]
        else:
            encoded = list(_three(node, numbers(node, text, "value"), "<srgb> value"))
        r, g, b = (float(c) for c in srgb_to_linear(np.array(encoded)))
        return (r, g, b)
    if node.tag == "spectrum":
        return spectrum(node, emitter=emitter)
    raise node.error(f"<{node.tag}> is not a colour; give <rgb>, <spectrum> or a texture")


def spectrum(node: Node, *, emitter: bool) -> Color:
    check_attributes(node, ("name", "value"))
    text = attribute(node, "value").strip()
    if ":" not in text:
        values = numbers(node, text, "value")
        if len(values) != 1:
            raise node.error(
                "a <spectrum> value is one number or wavelength:value pairs "
                '(value="400:0.1, 500:0.5, 600:0.8"); use <rgb> for three channels'
            )
        return emitter_spectrum_to_rgb(values[0]) if emitter else (values[0],) * 3
    wavelengths: list[float] = []
    amounts: list[float] = []
    for pair in (p for p in re.split(r"\s*,\s*|\s+", text) if p):
        if pair.count(":") != 1:
            raise node.error(
                f"'{pair}' in the spectrum is not a wavelength:value pair (e.g. 500:0.4)"
            )
        wavelength, amount = pair.split(":")
        wavelengths.append(number(node, wavelength, "a wavelength"))
        amounts.append(number(node, amount, "a spectrum value"))
    if len(wavelengths) < 2 or any(
        b <= a for a, b in zip(wavelengths, wavelengths[1:], strict=False)
    ):
        raise node.error(
            "a spectrum needs at least two wavelengths, in increasing order (nanometres)"
        )
    return spectrum_to_rgb(wavelengths, amounts, emitter=emitter)


def point(node: Node) -> tuple[float, float, float]:
    """A ``<point>`` or ``<vector>``: x= y= z= (each defaulting to 0) or value="x, y, z"."""
    check_attributes(node, ("name", "value", "x", "y", "z"))
    if "value" in node.attrib:
        if {"x", "y", "z"} & set(node.attrib):
            raise node.error('give either value="x, y, z" or x= y= z=, not both')
        values = numbers(node, node.attrib["value"], "value")
        if len(values) == 1:
            values = values * 3
        if len(values) != 3:
            raise node.error(f"value has {len(values)} numbers; a point needs 3 (x, y, z)")
        return (values[0], values[1], values[2])
    x, y, z = (number(node, node.attrib.get(axis, "0"), axis) for axis in "xyz")
    return (x, y, z)


def _xyz(node: Node, default: float) -> np.ndarray:
    if "value" in node.attrib:
        if {"x", "y", "z"} & set(node.attrib):
            raise node.error('give either value="..." or x= y= z=, not both')
        values = numbers(node, node.attrib["value"], "value")
        if len(values) == 1:
            values = values * 3
        if len(values) != 3:
            raise node.error(f"value has {len(values)} numbers; give 1 or 3")
        return np.array(values)
    return np.array([number(node, node.attrib.get(axis, str(default)), axis) for axis in "xyz"])


def rotation_matrix(axis: np.ndarray, degrees: float) -> np.ndarray:
    """A right-handed rotation about ``axis`` (normalised here), as a 3x3 matrix."""
    axis = axis / np.linalg.norm(axis)
    angle = math.radians(degrees)
    cross = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return (
        math.cos(angle) * np.eye(3)
        + math.sin(angle) * cross
        + (1.0 - math.cos(angle)) * np.outer(axis, axis)
    )


def look_at(origin: np.ndarray, target: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Mitsuba's look_at: columns left (up x dir), up, dir (toward target), origin."""
    direction = target - origin
    if not np.linalg.norm(direction) > 0:
        raise ValueError("origin and target are the same point; move one")
    direction = direction / np.linalg.norm(direction)
    left = np.cross(up, direction)
    if not np.linalg.norm(left) > 1e-9:
        raise ValueError("up is zero or parallel to the view direction (target - origin)")
    left = left / np.linalg.norm(left)
    new_up = np.cross(direction, left)
    matrix = np.eye(4)
    matrix[:3, 0], matrix[:3, 1], matrix[:3, 2], matrix[:3, 3] = left, new_up, direction, origin
    return matrix


def operation(node: Node) -> np.ndarray:
    """The 4x4 matrix of one transform operation."""
    matrix = np.eye(4)
    if node.tag == "translate":
        check_attributes(node, ("x", "y", "z", "value"))
        matrix[:3, 3] = _xyz(node, 0.0)
    elif node.tag == "scale":
        check_attributes(node, ("x", "y", "z", "value"))
        matrix[:3, :3] = np.diag(_xyz(node, 1.0))
    elif node.tag == "rotate":
        check_attributes(node, ("x", "y", "z", "value", "angle"))
        axis = _xyz(node, 0.0)
        if not np.linalg.norm(axis) > 0:
            raise node.error('<rotate> needs a non-zero axis (x= y= z= or value="x y z")')
        matrix[:3, :3] = rotation_matrix(axis, number(node, attribute(node, "angle"), "angle"))
    elif node.tag == "matrix":
        check_attributes(node, ("value",))
        values = numbers(node, attribute(node, "value"), "value")
        if len(values) == 9:
            matrix[:3, :3] = np.array(values).reshape(3, 3)
        elif len(values) == 16:
            matrix = np.array(values).reshape(4, 4)
        else:
            raise node.error(f"value has {len(values)} numbers; a matrix has 16 (or 9), row by row")
    elif node.tag == "lookat":
        check_attributes(node, ("origin", "target", "up"))
        origin, target = (
            np.array(_three(node, numbers(node, attribute(node, key), key), key))
            for key in ("origin", "target")
        )
        up = np.array(_three(node, numbers(node, node.attrib.get("up", "0, 1, 0"), "up"), "up"))
        try:
            matrix = look_at(origin, target, up)
        except ValueError as error:
            raise node.error(str(error)) from None
    else:
        raise node.error(
            f"unknown transform operation <{node.tag}>; use one of: {', '.join(_TRANSFORM_OPS)}"
        )
    return matrix


def transform(node: Node) -> np.ndarray:
    """A ``<transform>``: its operations applied in written order (each after the ones above)."""
    for name in node.attrib:
        if name != "name":
            raise node.error(f"unknown attribute '{name}' on <transform>; it takes name")
    matrix = np.eye(4)
    for child in node.children:
        matrix = operation(child) @ matrix
    if not np.isfinite(matrix).all():
        raise node.error("the transform is not finite")
    return matrix


@dataclass(frozen=True)
class UvTransform:
    """A 2D affine map of texture coordinates (Mitsuba's ``to_uv``): uv' = A uv + b."""

    linear: np.ndarray
    offset: np.ndarray


def uv_transform(node: Node) -> UvTransform:
    """``to_uv``: the 4x4 transform's x, y rows and columns plus its translation, as Mitsuba
    reduces it to a 2D affine map."""
    matrix = transform(node)
    if not np.allclose(matrix[3], (0.0, 0.0, 0.0, 1.0)):
        raise node.error("a to_uv transform cannot be projective")
    return UvTransform(matrix[:2, :2].copy(), matrix[:2, 3].copy())

"""Mitsuba textures and texturable parameters -> fiiRay textures.

- ``bitmap`` -> ``image``: ``filename``, ``filter_type`` (``bilinear``, Mitsuba's default, or
  ``nearest``), ``wrap_mode`` (``repeat``, ``mirror``, ``clamp``), ``raw`` (true: the texels
  are data, read linearly; false: 8- and 16-bit files are sRGB-decoded, float files linear, as
  fiiRay's ``colorSpace="auto"``), ``to_uv``. Mitsuba drops an alpha channel; so does fiiRay's
  colour lookup, and a texture read as a number is its luminance (grey images: the grey).
- ``checkerboard``: ``color0``, ``color1`` (constants), ``to_uv``; as a 2 x 2 image with
  nearest filtering (Mitsuba's checkerboard is unfiltered, fiiRay's is footprint-filtered).
- ``to_uv`` (Mitsuba's 2D affine map of uvs) becomes fiiRay's scaleU/scaleV/rotation/offset,
  after conjugating with the v flip between the two conventions (Mitsuba's v runs down the
  image, fiiRay's up); maps with shear are refused.
- ``mesh_attribute`` named ``vertex_color`` -> ``vertexColor`` (the mesh's colours: PLY
  red/green/blue, r/g/b or color_0..2, serialized vertex colours); other attributes (face
  colours, custom vertex attributes) are refused.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from fiiray.image_input import ImageInputError, read_texture_image
from fiiray.mitsuba import values
from fiiray.mitsuba.plugin import Plugin
from fiiray.mitsuba.xml_reader import Node
from fiiray.scene_loader import TextureRef, TextureSpec

if TYPE_CHECKING:
    from fiiray.mitsuba.importer import MitsubaImporter

__all__ = [
    "TEXTURE_TYPES",
    "color_param",
    "constant_color",
    "declared_texture",
    "number_param",
    "texture_ref",
]

TEXTURE_TYPES = ("bitmap", "checkerboard", "mesh_attribute")
_FIIRAY_TYPES = {"bitmap": "image", "checkerboard": "checkerboard", "mesh_attribute": "vertexColor"}
_UNSUPPORTED = {
    "volume": "volume textures are not supported by fiiRay",
    "rgb": "",
}
_COLOUR_TAGS = ("rgb", "srgb", "spectrum")
_FLIP = np.diag([1.0, -1.0])
_UP = np.array([0.0, 1.0])


def constant_color(
    plugin: Plugin, name: str, default: tuple[float, float, float], *, emitter: bool = False
) -> tuple[float, float, float]:
    node = plugin.take(name, (*_COLOUR_TAGS, "float"))
    if node is None:
        return default
    if node.tag == "float":
        values.check_attributes(node, ("name", "value"))
        v = values.number(node, values.attribute(node, "value"), f"'{name}'")
        return (v, v, v)
    return values.color(node, emitter=emitter)


def color_param(
    imp: MitsubaImporter, plugin: Plugin, name: str, default: float, *, emitter: bool = False
) -> tuple[float, float, float] | TextureRef:
    """A colour parameter: a constant (<rgb>, <spectrum>, <float>) or a texture."""
    node = plugin.property_node(name)
    if node is not None and imp.resolve(node).tag == "texture":
        return texture_ref(imp, plugin.take(name) or node, as_number=False)
    return constant_color(plugin, name, (default,) * 3, emitter=emitter)


def number_param(
    imp: MitsubaImporter, plugin: Plugin, name: str, default: float
) -> float | TextureRef:
    """A number parameter: a <float> or a texture (read as a number)."""
    node = plugin.property_node(name)
    if node is not None and imp.resolve(node).tag == "texture":
        return texture_ref(imp, plugin.take(name) or node, as_number=True)
    if node is not None and imp.resolve(node).tag in _COLOUR_TAGS:
        taken = plugin.take(name)
        assert taken is not None
        r, g, b = values.color(taken, emitter=False)
        if not (r == g == b):
            raise taken.error(f"'{name}' is a number; give one value, not a colour")
        return r
    return plugin.float(name, default)


def _mapping(node: Node, transform: values.UvTransform, *, pattern: bool) -> dict[str, Any]:
    """fiiRay's texture mapping parameters for Mitsuba's ``to_uv`` (uv' = A uv + b).

    fiiRay's mesh uvs are Mitsuba's flipped, uv_f = F uv_m + e (F = diag(1, -1), e = (0, 1)).
    An image is looked up by fiiRay at F uv' + e, so fiiRay's map is F A F with offset
    F A e + F b + e; a pattern evaluated at uv' itself would need A F, A e + b.
    """
    a, b = transform.linear, transform.offset
    if pattern:
        linear, offset = a @ _FLIP, a @ _UP + b
    else:
        linear, offset = _FLIP @ a @ _FLIP, _FLIP @ a @ _UP + _FLIP @ b + _UP
    if np.allclose(linear, np.eye(2)) and np.allclose(offset, 0.0):
        return {}
    m0, m1 = linear[:, 0], linear[:, 1]
    scale_u = float(np.linalg.norm(m0))
    if not scale_u > 0:
        raise node.error("the to_uv transform is singular")
    angle = math.atan2(m0[1], m0[0])
    c, s = math.cos(angle), math.sin(angle)
    along, scale_v = c * m1[0] + s * m1[1], -s * m1[0] + c * m1[1]
    if abs(along) > 1e-6 * max(scale_u, abs(scale_v)):
        raise node.error(
            "the to_uv transform shears the texture (its axes are not perpendicular after "
            "scaling); fiiRay's textures take scale, rotation and offset only"
        )
    return {
        "scaleU": scale_u,
        "scaleV": float(scale_v),
        "rotation": math.degrees(angle),
        "offsetU": float(offset[0]),
        "offsetV": float(offset[1]),
    }


def _bitmap(imp: MitsubaImporter, plugin: Plugin, spec: TextureSpec) -> None:
    node = plugin.node
    candidate, resolved, where = imp.plugin_file(plugin, "texture image")
    filter_type = plugin.choice("filter_type", "bilinear", ("bilinear", "nearest"))
    wrap = plugin.choice("wrap_mode", "repeat", ("repeat", "mirror", "clamp"))
    raw = plugin.boolean("raw", False)
    spec.params.update(filter=filter_type, wrap=wrap)
    transform_node = plugin.take("to_uv", ("transform",))
    if transform_node is not None:
        spec.params.update(_mapping(node, values.uv_transform(transform_node), pattern=False))
    try:
        spec.pixels, spec.linear = read_texture_image(resolved, "linear" if raw else "auto")
    except ImageInputError as error:
        raise where.error(str(error)) from None
    spec.path = candidate
    plugin.finish(("filename", "filter_type", "wrap_mode", "raw", "to_uv"))


def _checkerboard(imp: MitsubaImporter, plugin: Plugin, spec: TextureSpec) -> None:
    """Mitsuba's checkerboard is unfiltered (color0 where u' and v' fall in the same half of
    their unit square), fiiRay's is box-filtered over the ray footprint: so it becomes the 2 x 2
    image [[color0, color1], [color1, color0]] looked up with nearest filtering, which is
    Mitsuba's pattern exactly."""
    colours = {}
    for name, default in (("color0", 0.4), ("color1", 0.2)):
        node = plugin.property_node(name)
        if node is not None and imp.resolve(node).tag == "texture":
            raise node.error("a checkerboard's colours must be constants in fiiRay")
        colours[name] = constant_color(plugin, name, (default,) * 3)
    c0, c1 = colours["color0"], colours["color1"]
    spec.type = "image"
    spec.pixels = np.array([[c0, c1], [c1, c0]], dtype=np.float32)
    spec.linear = True
    spec.params.update(filter="nearest", wrap="repeat")
    transform_node = plugin.take("to_uv", ("transform",))
    if transform_node is not None:
        spec.params.update(
            _mapping(plugin.node, values.uv_transform(transform_node), pattern=False)
        )
    plugin.finish(("color0", "color1", "to_uv"))


def _mesh_attribute(plugin: Plugin) -> None:
    attribute = plugin.string("name", "")
    if attribute != "vertex_color":
        raise plugin.node.error(
            f"the mesh attribute '{attribute}' is not supported: fiiRay meshes carry vertex "
            'colours only (name="vertex_color"), no face or custom attributes'
        )
    plugin.finish(("name",))


def texture_ref(imp: MitsubaImporter, node: Node, *, as_number: bool) -> TextureRef:
    """The fiiRay texture of a ``<texture>`` (or a ``<ref>`` to one), made once."""
    node = imp.resolve(node)
    if node.tag != "texture":
        raise node.error(f"a <{node.tag}> is given where a <texture> is needed")
    cached = imp.texture_of.get((id(node), "any"))
    if cached is not None:
        return TextureRef(cached)
    plugin = Plugin(node, imp.resolve)
    kind = plugin.type
    if kind in _UNSUPPORTED and _UNSUPPORTED[kind]:
        raise node.error(f"the Mitsuba texture '{kind}' is not supported: {_UNSUPPORTED[kind]}")
    if kind not in TEXTURE_TYPES:
        raise node.error(
            f"unknown texture type '{kind}'; fiiRay imports: {', '.join(TEXTURE_TYPES)}"
        )
    name = imp.unique_name(node, f"{kind}-{node.line}")
    spec = TextureSpec(name, _FIIRAY_TYPES[kind], {}, imp.origin(node))
    if kind == "bitmap":
        _bitmap(imp, plugin, spec)
    elif kind == "checkerboard":
        _checkerboard(imp, plugin, spec)
    else:
        _mesh_attribute(plugin)
    imp.textures[name] = spec
    imp.texture_of[(id(node), "any")] = name
    return TextureRef(name)


def declared_texture(imp: MitsubaImporter, node: Node) -> None:
    """A top-level <texture id="...">: made when something refers to it; its type is checked
    now."""
    kind = node.attrib.get("type", "")
    if kind in _UNSUPPORTED and _UNSUPPORTED[kind]:
        raise node.error(f"the Mitsuba texture '{kind}' is not supported: {_UNSUPPORTED[kind]}")
    if kind not in TEXTURE_TYPES:
        raise node.error(
            f"unknown texture type '{kind}'; fiiRay imports: {', '.join(TEXTURE_TYPES)}"
        )

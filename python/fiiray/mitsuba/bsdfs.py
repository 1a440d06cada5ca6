"""Mitsuba BSDFs -> fiiRay materials.

- ``diffuse`` (reflectance) -> ``diffuse`` (color);
- ``dielectric`` (int_ior / ext_ior, untinted) -> ``glass`` (ior = int_ior / ext_ior);
- ``thindielectric``, ``roughdielectric``, ``conductor``, ``roughconductor`` (material, eta,
  k, alpha, alpha_u, alpha_v, distribution), ``plastic``, ``roughplastic`` -> the fiiRay types
  of the same names (``energyCompensation`` off: Mitsuba has none);
- ``twosided`` (one bsdf) -> the bsdf itself (fiiRay's opaque materials reflect on both sides);
- ``blendbsdf`` (weight, bsdf_0, bsdf_1) -> ``mix`` (a = bsdf_1, b = bsdf_0, ratio = weight);
- ``mask`` -> ``mask``; ``bumpmap`` -> ``bumpmap``; ``normalmap`` -> ``normalmap``;
- ``null`` -> ``mask`` with opacity 0 (rays pass).

IORs may be numbers or Mitsuba's names (:data:`IOR_NAMES`). Types fiiRay lacks (``principled``,
``principledthin``, ``hair``, ``measured``, polarised ones) are refused by name.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from fiiray.errors import did_you_mean
from fiiray.mitsuba import textures
from fiiray.mitsuba.plugin import Plugin
from fiiray.mitsuba.xml_reader import Node
from fiiray.scene_loader import MaterialSpec
from fiiray.schema import types_of

if TYPE_CHECKING:
    from fiiray.mitsuba.importer import MitsubaImporter

__all__ = ["BSDF_TYPES", "IOR_NAMES", "default_material", "import_bsdf", "is_one_sided"]

# Refractive indices Mitsuba knows by name (its documentation's table for the dielectric
# plugins: values at about 589 nm, from standard references such as the CRC Handbook).
IOR_NAMES = {
    "vacuum": 1.0,
    "helium": 1.00004,
    "hydrogen": 1.00013,
    "air": 1.00028,
    "carbon dioxide": 1.00045,
    "water": 1.3330,
    "acetone": 1.36,
    "ethanol": 1.361,
    "carbon tetrachloride": 1.461,
    "glycerol": 1.4729,
    "benzene": 1.501,
    "silicone oil": 1.52045,
    "bromine": 1.661,
    "water ice": 1.31,
    "fused quartz": 1.458,
    "pyrex": 1.470,
    "acrylic glass": 1.49,
    "polypropylene": 1.49,
    "bk7": 1.5046,
    "sodium chloride": 1.544,
    "amber": 1.55,
    "pet": 1.5750,
    "diamond": 2.419,
}
BSDF_TYPES = (
    "diffuse",
    "dielectric",
    "thindielectric",
    "roughdielectric",
    "conductor",
    "roughconductor",
    "plastic",
    "roughplastic",
    "twosided",
    "blendbsdf",
    "mask",
    "bumpmap",
    "normalmap",
    "null",
)
_UNSUPPORTED = {
    "principled": "fiiRay has no principled (Disney) material yet",
    "principledthin": "fiiRay has no principled (Disney) material yet",
    "hair": "fiiRay has no hair material",
    "measured": "fiiRay has no measured (RGL) materials",
    "pplastic": "polarised materials are not supported by fiiRay",
    "polarizer": "polarised materials are not supported by fiiRay",
    "retarder": "polarised materials are not supported by fiiRay",
    "circular": "polarised materials are not supported by fiiRay",
}
# Mitsuba types whose fiiRay counterpart came with the microfacet materials.
_NATIVE_NAMES = {
    "thindielectric": "thindielectric",
    "roughdielectric": "roughdielectric",
    "conductor": "conductor",
    "roughconductor": "roughconductor",
    "plastic": "plastic",
    "roughplastic": "roughplastic",
}
_ONE_SIDED = ("diffuse", "conductor", "roughconductor", "plastic", "roughplastic")


def _native_type(plugin: Plugin, name: str) -> str:
    if name not in types_of("material"):
        raise plugin.node.error(
            f"{plugin.describe()} needs fiiRay's '{name}' material, which this fiiRay does not "
            "have yet (it comes with the microfacet materials); the scene cannot be imported"
        )
    return name


def _ior(plugin: Plugin, name: str, default: str) -> float:
    node = plugin.take(name, ("float", "string"))
    if node is None:
        return IOR_NAMES[default]
    value = node.attrib.get("value", "")
    if node.tag == "string":
        key = value.strip().lower()
        if key not in IOR_NAMES:
            hint = did_you_mean(key, IOR_NAMES)
            raise node.error(
                f"'{value}' is not an index of refraction Mitsuba names; {hint}use a number or "
                f"one of: {', '.join(IOR_NAMES)}"
            )
        return IOR_NAMES[key]
    from fiiray.mitsuba.values import number

    ior = number(node, value, f"'{name}'")
    if not ior > 0:
        raise node.error(f"'{name}' is {ior:g}; an index of refraction is > 0")
    return ior


def _relative_ior(plugin: Plugin, default_int: str, *, strictly_above_one: bool) -> float:
    ior = _ior(plugin, "int_ior", default_int) / _ior(plugin, "ext_ior", "air")
    low = 1.001 if strictly_above_one else 1.0
    if ior < low:
        raise plugin.node.error(
            f"int_ior / ext_ior is {ior:.4g}; fiiRay's dielectrics need the inside to be the "
            f"denser medium (>= {low:g}): flip the shape's normals and swap the two instead"
        )
    return min(ior, 10.0)


def _roughness(
    imp: MitsubaImporter, plugin: Plugin, params: dict[str, Any], native: str, anisotropic: bool
) -> None:
    params["distribution"] = plugin.choice("distribution", "beckmann", ("beckmann", "ggx"))
    schema = types_of("material")[native]
    if plugin.has("alpha_u") or plugin.has("alpha_v"):
        if not anisotropic:
            raise plugin.node.error(f"{plugin.describe()} takes alpha only, not alpha_u/alpha_v")
        if plugin.has("alpha"):
            raise plugin.node.error("give alpha, or alpha_u and alpha_v, not both")
        params["alphaU"] = textures.number_param(imp, plugin, "alpha_u", 0.1)
        params["alphaV"] = textures.number_param(imp, plugin, "alpha_v", 0.1)
    else:
        params["alpha"] = textures.number_param(imp, plugin, "alpha", 0.1)
    params["sampleVisible"] = plugin.boolean("sample_visible", True)
    # Mitsuba's masking-shadowing is the separable G1 G1, and it has no energy compensation.
    params["shadowing"] = "separable"
    if schema.by_xml_name("energyCompensation") is not None:
        params["energyCompensation"] = False


def _conductor_ior(plugin: Plugin, params: dict[str, Any]) -> None:
    material = plugin.string("material", None)
    if material is not None:
        if plugin.has("eta") or plugin.has("k"):
            raise plugin.node.error("give material, or eta and k, not both")
        native = types_of("material")[params["_type"]].by_xml_name("material")
        choices = native.choices if native is not None else ()
        if material not in choices:
            hint = did_you_mean(material, choices)
            node = plugin.property_node("material") or plugin.node
            raise node.error(
                f"'{material}' is not a conductor fiiRay knows; {hint}use one of: "
                f"{', '.join(choices)}"
            )
        params["material"] = material
        return
    if plugin.has("eta") or plugin.has("k"):
        params["eta"] = textures.constant_color(plugin, "eta", (0.0, 0.0, 0.0))
        params["k"] = textures.constant_color(plugin, "k", (1.0, 1.0, 1.0))
        if not plugin.has("eta"):
            params["eta"] = (0.0, 0.0, 0.0)


def _inner(imp: MitsubaImporter, plugin: Plugin) -> Node:
    inner = plugin.nested("bsdf")
    if len(inner) != 1:
        raise plugin.node.error(f"{plugin.describe()} wraps exactly one bsdf; it has {len(inner)}")
    return inner[0]


def _map(imp: MitsubaImporter, plugin: Plugin) -> tuple[str, dict[str, Any], tuple[str, ...]]:
    """(fiiRay type, parameters, Mitsuba properties read) of a BSDF plugin."""
    kind = plugin.type
    params: dict[str, Any] = {}
    if kind == "diffuse":
        params["color"] = textures.color_param(imp, plugin, "reflectance", 0.5)
        return "diffuse", params, ("reflectance",)
    if kind == "dielectric":
        params["ior"] = _relative_ior(plugin, "bk7", strictly_above_one=False)
        for name in ("specular_reflectance", "specular_transmittance"):
            if plugin.has(name) and textures.constant_color(plugin, name, (1.0,) * 3) != (1.0,) * 3:
                raise plugin.node.error(
                    f"a tinted dielectric ({name} != 1) is not supported by fiiRay's glass; "
                    "remove the tint"
                )
        return (
            "glass",
            params,
            ("int_ior", "ext_ior", "specular_reflectance", "specular_transmittance"),
        )
    if kind in ("thindielectric", "roughdielectric"):
        native = _native_type(plugin, _NATIVE_NAMES[kind])
        params["ior"] = _relative_ior(plugin, "bk7", strictly_above_one=kind == "roughdielectric")
        params["specularReflectance"] = textures.color_param(
            imp, plugin, "specular_reflectance", 1.0
        )
        params["specularTransmittance"] = textures.color_param(
            imp, plugin, "specular_transmittance", 1.0
        )
        reads = ("int_ior", "ext_ior", "specular_reflectance", "specular_transmittance")
        if kind == "roughdielectric":
            _roughness(imp, plugin, params, native, anisotropic=True)
            reads += ("distribution", "alpha", "alpha_u", "alpha_v", "sample_visible")
        return native, params, reads
    if kind in ("conductor", "roughconductor"):
        native = _native_type(plugin, _NATIVE_NAMES[kind])
        params["_type"] = native
        _conductor_ior(plugin, params)
        del params["_type"]
        params["specularReflectance"] = textures.color_param(
            imp, plugin, "specular_reflectance", 1.0
        )
        reads = ("material", "eta", "k", "specular_reflectance")
        if kind == "roughconductor":
            _roughness(imp, plugin, params, native, anisotropic=True)
            reads += ("distribution", "alpha", "alpha_u", "alpha_v", "sample_visible")
        return native, params, reads
    if kind in ("plastic", "roughplastic"):
        native = _native_type(plugin, _NATIVE_NAMES[kind])
        params["ior"] = _relative_ior(plugin, "polypropylene", strictly_above_one=False)
        params["diffuseReflectance"] = textures.color_param(imp, plugin, "diffuse_reflectance", 0.5)
        params["specularReflectance"] = textures.color_param(
            imp, plugin, "specular_reflectance", 1.0
        )
        params["nonlinear"] = plugin.boolean("nonlinear", False)
        reads = ("int_ior", "ext_ior", "diffuse_reflectance", "specular_reflectance", "nonlinear")
        if kind == "roughplastic":
            _roughness(imp, plugin, params, native, anisotropic=False)
            reads += ("distribution", "alpha", "sample_visible")
        return native, params, reads
    if kind == "blendbsdf":
        inner = plugin.nested("bsdf")
        if len(inner) != 2:
            raise plugin.node.error(f"a blendbsdf blends two bsdfs; it has {len(inner)}")
        params["ratio"] = textures.number_param(imp, plugin, "weight", 0.5)
        params["a"] = import_bsdf(imp, inner[1])
        params["b"] = import_bsdf(imp, inner[0])
        return "mix", params, ("weight",)
    if kind == "mask":
        params["opacity"] = textures.number_param(imp, plugin, "opacity", 0.5)
        params["material"] = import_bsdf(imp, _inner(imp, plugin))
        return "mask", params, ("opacity",)
    if kind == "bumpmap":
        texture_nodes = [n for n in plugin.nested("texture")]
        height = plugin.take("texture") if plugin.has("texture") else None
        if height is None and len(texture_nodes) == 1:
            height = texture_nodes[0]
        if height is None:
            raise plugin.node.error("a bumpmap needs a height <texture>; add one")
        params["height"] = textures.texture_ref(imp, height, as_number=True)
        params["scale"] = plugin.float("scale", 1.0)
        params["material"] = import_bsdf(imp, _inner(imp, plugin))
        return "bumpmap", params, ("texture", "scale")
    if kind == "normalmap":
        node = plugin.take("normalmap")
        if node is None:
            raise plugin.node.error('a normalmap needs <texture name="normalmap" .../>; add it')
        params["normals"] = textures.texture_ref(imp, node, as_number=False)
        params["material"] = import_bsdf(imp, _inner(imp, plugin))
        params["tangentSpace"] = "mitsuba"
        return "normalmap", params, ("normalmap",)
    if kind == "null":
        params["opacity"] = 0.0
        params["material"] = default_material(imp)
        return "mask", params, ()
    raise AssertionError(kind)


def import_bsdf(imp: MitsubaImporter, node: Node) -> str:
    """The name of the fiiRay material a ``<bsdf>`` becomes (one per Mitsuba bsdf)."""
    node = imp.resolve(node)
    cached = imp.material_of.get(id(node))
    if cached is not None:
        return cached
    if node.tag != "bsdf":
        raise node.error(f"a <{node.tag}> is given where a <bsdf> is needed")
    plugin = Plugin(node, imp.resolve)
    kind = plugin.type
    if kind in _UNSUPPORTED:
        raise node.error(f"the Mitsuba bsdf '{kind}' is not supported: {_UNSUPPORTED[kind]}")
    if kind == "twosided":
        inner = plugin.nested("bsdf")
        plugin.finish(())
        if len(inner) == 2:
            raise node.error(
                "a twosided bsdf with different front and back bsdfs is not supported by "
                "fiiRay; give one bsdf"
            )
        if len(inner) != 1:
            raise node.error("a twosided bsdf wraps one bsdf; add it")
        if inner[0].attrib.get("type") in ("dielectric", "roughdielectric", "thindielectric"):
            raise inner[0].error("twosided cannot wrap a transmissive bsdf")
        name = import_bsdf(imp, inner[0])
        imp.material_of[id(node)] = name
        return name
    if kind not in BSDF_TYPES:
        hint = did_you_mean(kind, [*BSDF_TYPES, *_UNSUPPORTED])
        raise node.error(
            f"unknown bsdf type '{kind}'; {hint}fiiRay imports: {', '.join(BSDF_TYPES)}"
        )
    native, params, reads = _map(imp, plugin)
    extra = (
        [n for n in plugin.nested("bsdf")]
        if kind not in ("blendbsdf", "mask", "bumpmap", "normalmap")
        else []
    )
    if extra:
        raise extra[0].error(f"{plugin.describe()} does not wrap another bsdf")
    plugin.finish(reads)
    name = imp.unique_name(node, f"{kind}-{node.line}")
    imp.materials[name] = MaterialSpec(name, native, params, imp.origin(node))
    imp.material_of[id(node)] = name
    return name


def is_one_sided(imp: MitsubaImporter, node: Node) -> bool:
    """Whether Mitsuba shades the back of a surface with this bsdf black (not twosided)."""
    node = imp.resolve(node)
    kind = node.attrib.get("type")
    if kind in ("mask", "bumpmap", "normalmap"):
        inner = [imp.resolve(c) for c in node.children if c.tag in ("bsdf", "ref")]
        inner = [c for c in inner if c.tag == "bsdf"]
        return bool(inner) and is_one_sided(imp, inner[0])
    return kind in _ONE_SIDED


def default_material(imp: MitsubaImporter) -> str:
    """Mitsuba's bsdf for a shape without one: diffuse with reflectance 0.5."""
    name = "mitsuba-default-diffuse"
    if name not in imp.materials:
        from fiiray.scene_loader import Origin

        imp.materials[name] = MaterialSpec(
            name, "diffuse", {"color": (0.5, 0.5, 0.5)}, Origin(imp.file, "a shape without bsdf")
        )
        imp._names.add(name)
    return name

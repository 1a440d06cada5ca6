"""Convert a parsed fiiRay scene to a Mitsuba 3 ``load_dict`` dict.

Only what both renderers express exactly is converted; anything else raises
:class:`UnsupportedFeature` rather than being approximated, because the point of the comparison
is that a disagreement means a bug in one of them, not a translation choice.

fiiRay -> Mitsuba 3:

- mesh instance -> ``mi.Mesh`` with the instance transform baked into the vertices;
- ``diffuse`` (color) -> ``twosided`` ``diffuse`` (reflectance);
- ``perfectSpecular`` (color) -> ``twosided`` ``conductor`` with material ``none`` and the tint
  as ``specular_reflectance``;
- ``glass`` (color, ior) -> ``dielectric``, ``int_ior`` = ior, ``ext_ior`` = 1, the tint as
  ``specular_transmittance`` (fiiRay tints refraction only);
- ``roughconductor``, ``roughdielectric``, ``roughplastic`` -> Mitsuba's plugins of those names
  (fiiRay's are Mitsuba's models; a rough conductor must have ``energyCompensation`` false, as
  Mitsuba has no such term), opaque ones in ``twosided``; ``normalmap`` -> ``normalmap`` around
  the converted material;
- image textures -> ``bitmap`` (``raw`` for linear ones, the same wrap mode and uv transform).
  Mitsuba's bitmaps have no MIP maps: fiiRay's trilinear lookups become Mitsuba's bilinear ones,
  which agree where a texel covers more than a pixel. Mitsuba reads a mesh's v downward from
  the image's top row (its OBJ loader flips v to make up for it), so the meshes are given
  1 - v;
- one-sided ``emitter`` (radiance) -> ``area`` emitter on a black ``diffuse``;
- constant environment -> ``constant`` emitter;
- image environment -> ``envmap`` with the same file and scale; fiiRay's map frame (Blender's:
  top row +z, middle column +x, u = 1/4 toward +y) is Mitsuba's (top +y, u = 1/4 toward +x,
  u = 1/2 toward +z) turned by ``MITSUBA_ENVMAP_FRAME``, then by the scene's own rotation. The
  two place texel centres half a texel apart along u, so compare each renderer with its own
  converged image on maps with sharp detail;
- ``pinhole`` camera -> ``perspective``, ``fov_axis`` = ``y``, ``to_world`` = look_at;
- box filter, independent sampler -> ``box`` rfilter, ``independent`` sampler;
- ``path`` integrator, max_depth -> ``path``, the same ``max_depth``, ``rr_depth`` = 3.

Why these choices:

- Meshes go in as ``mi.Mesh`` objects built in memory with the instance transform applied to
  the positions (float64, then float32) and the inverse transpose to the normals, so no files
  are written. fiiRay computes the geometric normal from the *transformed* vertices, so a
  mirroring transform turns a mesh inside out in both renderers alike. An instanced mesh becomes
  one Mitsuba mesh per instance (the scenes compared are small).
- fiiRay's opaque BSDFs (Lambert, mirror) reflect on whichever side they are seen from; Mitsuba's
  are one-sided, hence ``twosided``. fiiRay emitters have a black BSDF; a Mitsuba shape without
  one would get the default grey ``diffuse``, hence the explicit black one.
- Path lengths: fiiRay's ``max_depth`` counts segments (1 = only emitters seen directly), as
  Mitsuba's ``max_depth`` does ("1 = only directly visible emission"). fiiRay applies Russian
  roulette after the bounce at vertex 3 (``kRouletteDepth`` in native/include/fiiray/
  integrator.h) with survival min(0.95, max(beta) * eta^2), which is Mitsuba's rule with
  ``rr_depth`` = 3 (Mitsuba increments its depth before the roulette test). Roulette does not
  change the expected value, only the noise.
- Camera: Mitsuba's ``look_at`` builds a camera frame whose +z is the view direction and whose
  +x is up × forward ("left"); the perspective sensor maps image x to camera −x, so image right
  is forward × up, fiiRay's ``right``, and image row 0 is up in both. ``bench.peers.agreement``
  checks this on an asymmetric scene (``check_orientation``).
"""

from __future__ import annotations

import math
from types import ModuleType
from typing import Any

import numpy as np

from fiiray.scene_loader import SceneDescription, TextureRef

__all__ = ["UnsupportedFeature", "import_mitsuba", "to_mitsuba"]

# Mitsuba's LLVM variants need an LLVM that knows the intrinsics Dr.Jit emits (LLVM 14/15 abort
# with "Cannot select: fminimum"), and 2 cores gain little from them; scalar_rgb always works.
DEFAULT_VARIANT = "scalar_rgb"
# Mitsuba's envmap frame in fiiRay's map frame (columns: Mitsuba's x, y, z axes).
MITSUBA_ENVMAP_FRAME = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
# fiiRay's Russian roulette starts after the bounce at this vertex (see the module docstring).
FIIRAY_RR_DEPTH = 3


class UnsupportedFeature(ValueError):
    """The scene uses something the converter cannot express exactly in Mitsuba."""


def import_mitsuba(variant: str = DEFAULT_VARIANT) -> ModuleType:
    """Mitsuba with ``variant`` set; an ImportError says how to install it."""
    try:
        import mitsuba as mi
    except ImportError as error:  # pragma: no cover - depends on the environment
        raise ImportError(
            "Mitsuba 3 is not installed; install the peers extra: pip install -e '.[peers]'"
        ) from error
    mi.set_variant(variant)
    return mi


def _rgb(value: Any) -> dict[str, Any]:
    return {"type": "rgb", "value": [float(c) for c in value]}


def _texture(mi: ModuleType, spec: Any) -> dict[str, Any]:
    params = spec.params
    if (
        spec.type != "image"
        or params.get("mapping", "uv") != "uv"
        or params.get("channel", "rgb") not in ("rgb",)
    ):
        raise UnsupportedFeature(
            f"texture '{spec.name}': only uv-mapped image textures of all channels convert"
        )
    rotation = math.radians(float(params.get("rotation", 0.0)))
    c, s = math.cos(rotation), math.sin(rotation)
    su, sv = float(params.get("scaleU", 1.0)), float(params.get("scaleV", 1.0))
    ou, ov = float(params.get("offsetU", 0.0)), float(params.get("offsetV", 0.0))
    # fiiRay: st = R(rotation) S uv + offset with v up; Mitsuba looks up with v down, and its
    # meshes are given 1 - v: conjugate the transform by that flip.
    flip = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 1.0], [0.0, 0.0, 1.0]])
    ours = np.array([[c * su, -s * sv, ou], [s * su, c * sv, ov], [0.0, 0.0, 1.0]])
    return {
        "type": "bitmap",
        "filename": str(spec.path),
        "raw": bool(spec.linear),
        "filter_type": "nearest" if params.get("filter") == "nearest" else "bilinear",
        "wrap_mode": params.get("wrap", "repeat"),
        "to_uv": mi.ScalarTransform3f((flip @ ours @ flip).tolist()),
    }


def _value(mi: ModuleType, description: SceneDescription, value: Any) -> Any:
    """A colour or a number, or the texture a TextureRef names, as Mitsuba takes it."""
    if isinstance(value, TextureRef):
        return _texture(mi, description.textures[value.name])
    if isinstance(value, tuple | list):
        return _rgb(value)
    return float(value)


def _rough(mi: ModuleType, params: dict[str, Any], description: SceneDescription) -> dict[str, Any]:
    if params.get("shadowing", "correlated") != "separable":
        raise UnsupportedFeature(
            "a rough material uses height-correlated shadowing; Mitsuba's is separable: set "
            "<shadowing>separable</shadowing> to compare"
        )
    out: dict[str, Any] = {
        "distribution": params.get("distribution", "beckmann"),
        "sample_visible": bool(params.get("sampleVisible", True)),
    }
    if "alphaU" in params or "alphaV" in params:
        alpha = params.get("alpha", 0.1)
        out["alpha_u"] = _value(mi, description, params.get("alphaU", alpha))
        out["alpha_v"] = _value(mi, description, params.get("alphaV", alpha))
    else:
        out["alpha"] = _value(mi, description, params.get("alpha", 0.1))
    return out


def _bsdf(mi: ModuleType, spec: Any, description: SceneDescription | None = None) -> dict[str, Any]:
    params = spec.params
    d = description
    if spec.type == "diffuse":
        reflectance = params.get("color", (0.8,) * 3)
        inner = {
            "type": "diffuse",
            "reflectance": _value(mi, d, reflectance) if d else _rgb(reflectance),
        }
        return {"type": "twosided", "bsdf": inner}
    if spec.type == "normalmap" and d is not None:
        nested = d.materials[params["material"]]
        return {
            "type": "normalmap",
            "normalmap": _value(mi, d, params["normals"]),
            "bsdf": _bsdf(mi, nested, d),
        }
    if spec.type == "roughconductor" and d is not None:
        if params.get("energyCompensation", True):
            raise UnsupportedFeature(
                f"material '{spec.name}' compensates multiple scattering; Mitsuba has no such "
                "term: set <energyCompensation>false</energyCompensation> to compare"
            )
        inner = {
            "type": "roughconductor",
            "material": params.get("material", "none"),
            **_rough(mi, params, d),
        }
        for ours, theirs in (
            ("eta", "eta"),
            ("k", "k"),
            ("specularReflectance", "specular_reflectance"),
        ):
            if ours in params:
                inner[theirs] = _value(mi, d, params[ours])
        return {"type": "twosided", "bsdf": inner}
    if spec.type == "roughdielectric" and d is not None:
        out = {
            "type": "roughdielectric",
            "int_ior": float(params.get("ior", 1.5042)),
            "ext_ior": 1.0,
            **_rough(mi, params, d),
        }
        for ours, theirs in (
            ("specularReflectance", "specular_reflectance"),
            ("specularTransmittance", "specular_transmittance"),
        ):
            if ours in params:
                out[theirs] = _value(mi, d, params[ours])
        return out
    if spec.type == "roughplastic" and d is not None:
        _rough(mi, params, d)  # the same checks; its alpha is a plain number
        inner = {
            "type": "roughplastic",
            "int_ior": float(params.get("ior", 1.4896)),
            "ext_ior": 1.0,
            "nonlinear": bool(params.get("nonlinear", False)),
            "distribution": params.get("distribution", "beckmann"),
            "alpha": float(params.get("alpha", 0.1)),
        }
        for ours, theirs in (
            ("diffuseReflectance", "diffuse_reflectance"),
            ("specularReflectance", "specular_reflectance"),
        ):
            if ours in params:
                inner[theirs] = _value(mi, d, params[ours])
        return {"type": "twosided", "bsdf": inner}
    if spec.type == "perfectSpecular":
        inner = {
            "type": "conductor",
            "material": "none",
            "specular_reflectance": _rgb(params.get("color", (1.0,) * 3)),
        }
        return {"type": "twosided", "bsdf": inner}
    if spec.type == "glass":
        return {
            "type": "dielectric",
            "int_ior": float(params.get("ior", 1.5)),
            "ext_ior": 1.0,
            "specular_reflectance": _rgb((1.0, 1.0, 1.0)),
            "specular_transmittance": _rgb(params.get("color", (1.0,) * 3)),
        }
    if spec.type == "emitter":
        return {"type": "diffuse", "reflectance": _rgb((0.0, 0.0, 0.0))}
    raise UnsupportedFeature(
        f"material '{spec.name}' of type '{spec.type}' has no exact Mitsuba counterpart in this "
        "converter (supported: diffuse, perfectSpecular, glass, roughconductor, roughdielectric, "
        "roughplastic, normalmap, one-sided emitter)"
    )


def _emitter(spec: Any) -> dict[str, Any] | None:
    if spec.type != "emitter":
        return None
    if spec.params.get("twoSided", False):
        # Mitsuba's area emitter is one-sided; two faces would double the triangles' light
        # sampling density differently from fiiRay's, so refuse rather than approximate.
        raise UnsupportedFeature(f"emitter '{spec.name}' is two-sided; only one-sided converts")
    return {"type": "area", "radiance": _rgb(spec.params.get("radiance", (1.0,) * 3))}


def _world_mesh(
    mi: ModuleType,
    name: str,
    mesh: Any,
    transform: np.ndarray,
    bsdf: dict[str, Any],
    emitter: dict[str, Any] | None,
) -> Any:
    """An ``mi.Mesh`` of ``mesh`` in world space (p' = M p, normals by the inverse transpose)."""
    m = np.asarray(transform, dtype=np.float64)
    positions = mesh.positions.astype(np.float64) @ m[:3, :3].T + m[:3, 3]
    normals = None
    if mesh.normals is not None:
        normals = mesh.normals.astype(np.float64) @ np.linalg.inv(m[:3, :3])
        lengths = np.linalg.norm(normals, axis=1, keepdims=True)
        normals = normals / np.where(lengths > 0, lengths, 1.0)
    props = mi.Properties()
    props["bsdf"] = mi.load_dict(bsdf)
    if emitter is not None:
        props["emitter"] = mi.load_dict(emitter)
    out = mi.Mesh(
        name,
        mesh.vertex_count,
        mesh.triangle_count,
        props=props,
        has_vertex_normals=normals is not None,
        has_vertex_texcoords=mesh.uvs is not None,
    )
    params = mi.traverse(out)
    params["vertex_positions"] = positions.astype(np.float32).ravel()
    params["faces"] = mesh.indices.astype(np.uint32).ravel()
    if normals is not None:
        params["vertex_normals"] = normals.astype(np.float32).ravel()
    if mesh.uvs is not None:
        uvs = mesh.uvs.astype(np.float32).copy()
        uvs[:, 1] = 1 - uvs[:, 1]  # Mitsuba's v runs down the image (see the module docstring)
        params["vertex_texcoords"] = uvs.ravel()
    params.update()
    return out


def _sensor(
    mi: ModuleType, description: SceneDescription, width: int, height: int, spp: int, extent: float
) -> dict[str, Any]:
    camera = description.camera
    if camera.type != "pinhole":
        raise UnsupportedFeature(f"camera type '{camera.type}'; only pinhole converts")
    p = camera.params
    to_world = mi.ScalarTransform4f().look_at(
        origin=[float(v) for v in p["pos"]],
        target=[float(v) for v in p["lookAt"]],
        up=[float(v) for v in p["up"]],
    )
    return {
        "type": "perspective",
        "fov": float(p.get("fov", 45.0)),
        "fov_axis": "y",
        "to_world": to_world,
        # fiiRay has no clipping planes: put Mitsuba's far outside anything in the scene.
        "near_clip": 1e-6 * extent,
        "far_clip": 1e3 * extent,
        "sampler": {"type": "independent", "sample_count": spp},
        "film": {
            "type": "hdrfilm",
            "width": width,
            "height": height,
            "pixel_format": "rgb",
            "rfilter": {"type": "box"},
        },
    }


def to_mitsuba(
    mi: ModuleType,
    description: SceneDescription,
    *,
    width: int | None = None,
    height: int | None = None,
    spp: int | None = None,
    max_depth: int | None = None,
) -> dict[str, Any]:
    """The Mitsuba scene dict of ``description`` (``mi`` with its variant already set).

    width, height, spp, max_depth default to the scene's render settings. The scene's filter,
    sampler and integrator are not taken over: the comparison always uses box, independent and
    Mitsuba's path tracer (the exact counterparts of fiiRay's box filter, independent sampler
    and `path`; other fiiRay integrators estimate the same image).
    """
    settings = description.settings
    width = settings.width if width is None else width
    height = settings.height if height is None else height
    spp = settings.spp if spp is None else spp
    max_depth = settings.max_depth if max_depth is None else max_depth

    scene: dict[str, Any] = {"type": "scene"}
    lows, highs = [], []
    for number, instance in enumerate(description.instances):
        mesh = description.meshes[instance.mesh].mesh
        if mesh.triangle_count == 0:
            continue  # fiiRay leaves such meshes out too
        material = description.materials[instance.material]
        shape = _world_mesh(
            mi,
            f"{instance.mesh}-{number}",
            mesh,
            instance.transform,
            _bsdf(mi, material, description),
            _emitter(material),
        )
        scene[f"shape_{number:04d}_{instance.mesh}"] = shape
        bbox = shape.bbox()
        lows.append(np.array(bbox.min))
        highs.append(np.array(bbox.max))
    cam_pos = np.asarray(description.camera.params["pos"], dtype=np.float64)
    lows.append(cam_pos)
    highs.append(cam_pos)
    extent = float(np.linalg.norm(np.max(highs, axis=0) - np.min(lows, axis=0)))
    extent = extent if math.isfinite(extent) and extent > 0 else 1.0

    if description.lights or description.sky is not None:
        raise UnsupportedFeature("lamps and skies do not convert (yet)")
    image = description.environment_image
    if image is not None:
        to_world = np.eye(4)
        to_world[:3, :3] = image.rotation @ MITSUBA_ENVMAP_FRAME
        scene["environment"] = {
            "type": "envmap",
            "filename": str(image.path),
            "scale": float(image.scale),
            "to_world": mi.ScalarTransform4f(to_world.tolist()),
        }
    elif any(c > 0 for c in description.environment):
        scene["environment"] = {"type": "constant", "radiance": _rgb(description.environment)}
    scene["sensor"] = _sensor(mi, description, width, height, spp, extent)
    scene["integrator"] = {
        "type": "path",
        "max_depth": int(max_depth),
        "rr_depth": FIIRAY_RR_DEPTH,
        "hide_emitters": False,
    }
    return scene

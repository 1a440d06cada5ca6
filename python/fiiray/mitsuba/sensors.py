"""Mitsuba sensors, films, filters, samplers and integrators -> fiiRay's camera and
RenderSettings.

- ``perspective`` -> ``pinhole``: ``fov`` along ``fov_axis`` (``x``, Mitsuba's default, ``y``,
  ``diagonal``, ``smaller``, ``larger``) or ``focal_length`` (``"50mm"``, Mitsuba's default:
  the diagonal field of view of a 36 x 24 mm film, 46.8 degrees), turned into fiiRay's
  vertical field of view. ``to_world``
  places it: its origin is the eye, +z the view direction, +y up (Mitsuba's camera frame has
  +x to the image's left, so a to_world with positive determinant is unmirrored).
- ``thinlens`` -> ``thinlens``: as perspective, plus ``aperture_radius`` and
  ``focus_distance`` (fiiRay's aperture is focalLength / fstop: written as focalLength =
  2 aperture_radius, fstop = 1).
- ``orthographic`` -> ``orthographic``: Mitsuba's view is 2 x 2/aspect scene units before
  ``to_world``, so a ``to_world`` scale s gives fiiRay's ``scale`` (half the image height)
  s / aspect.
- ``near_clip`` and ``far_clip``: fiiRay has no clipping planes; they are dropped with a
  warning (the image differs only where geometry lies closer than near_clip or beyond
  far_clip).
- ``hdrfilm``: ``width``, ``height`` (768 x 576 by default); a crop is refused; the pixel and
  component formats do not change the image and are ignored. ``rfilter``: ``box`` (radius 0.5),
  ``tent`` (radius), ``gaussian`` (Mitsuba's stddev; fiiRay's gaussian has sigma = radius / 3,
  so radius = 3 stddev, truncated at 3 rather than 4 sigma: a warning says so).
- samplers (``independent`` -> fiiRay's independent sampler; ``stratified``, ``multijitter``,
  ``orthogonal``, ``ldsampler`` -> its Sobol sampler): ``sample_count`` is spp, ``seed`` the
  seed.
- integrators: ``path`` and ``volpath`` (no media) -> ``path`` with max_depth; ``direct`` ->
  ``path`` with max_depth 2 (the same expectation: emitters seen and one bounce of direct light);
  ``ptracer`` -> ``light``; ``moment`` -> the integrator it wraps. ``rr_depth`` and the direct
  integrator's sample counts change the noise, not the image, and are not carried over.
"""

from __future__ import annotations

import math
import re
from typing import TYPE_CHECKING

import numpy as np

from fiiray.mitsuba.plugin import Plugin
from fiiray.mitsuba.xml_reader import Node
from fiiray.scene_loader import CameraSpec, Origin
from fiiray.settings import MAX_SAMPLES, resolution_problem

if TYPE_CHECKING:
    from fiiray.mitsuba.importer import MitsubaImporter

__all__ = ["INTEGRATOR_TYPES", "SENSOR_TYPES", "import_integrator", "import_sensor"]

SENSOR_TYPES = ("perspective", "thinlens", "orthographic")
INTEGRATOR_TYPES = ("path", "volpath", "direct", "ptracer", "moment")
_SAMPLERS = ("independent", "stratified", "multijitter", "orthogonal", "ldsampler")
_FILTERS = ("box", "tent", "gaussian")


def _film(imp: MitsubaImporter, sensor: Plugin) -> tuple[int, int]:
    films = sensor.nested("film")
    if len(films) > 1:
        raise films[1].error("a sensor takes one film")
    if not films:
        width, height = 768, 576
    else:
        film = Plugin(films[0], imp.resolve)
        if film.type != "hdrfilm":
            raise film.node.error(
                f"the film type '{film.type}' is not supported; fiiRay imports hdrfilm"
            )
        width, height = film.integer("width", 768), film.integer("height", 576)
        crop = [film.integer(n, d) for n, d in (("crop_offset_x", 0), ("crop_offset_y", 0))]
        crop += [film.integer(n, d) for n, d in (("crop_width", width), ("crop_height", height))]
        if crop != [0, 0, width, height]:
            raise film.node.error(
                "a cropped film is not supported by fiiRay yet; render the full image"
            )
        film.ignore("pixel_format", "component_format", "file_format", "banner")
        if film.boolean("sample_border", False):
            raise film.node.error("sample_border is not supported; remove it")
        _filter(imp, film)
        film.finish(
            (
                "width",
                "height",
                "crop_offset_x",
                "crop_offset_y",
                "crop_width",
                "crop_height",
                "pixel_format",
                "component_format",
                "file_format",
                "rfilter",
                "sample_border",
            )
        )
    problem = resolution_problem(width, height)
    if problem:
        raise (films[0] if films else sensor.node).error(problem)
    imp.settings_values.update(width=width, height=height)
    return width, height


def _filter(imp: MitsubaImporter, film: Plugin) -> None:
    filters = film.nested("rfilter")
    if len(filters) > 1:
        raise filters[1].error("a film takes one rfilter")
    if not filters:
        # Mitsuba's default is gaussian with stddev 0.5.
        imp.settings_values.update(filter="gaussian", filter_radius=1.5)
        imp.warn(
            film.node,
            "the film has no rfilter, so Mitsuba uses its gaussian (stddev 0.5, radius 2); "
            "fiiRay's gaussian of the same stddev has radius 1.5 (sigma = radius / 3)",
        )
        return
    plugin = Plugin(filters[0], imp.resolve)
    if plugin.type not in _FILTERS:
        raise plugin.node.error(
            f"the rfilter '{plugin.type}' is not supported; fiiRay imports: {', '.join(_FILTERS)}"
        )
    if plugin.type == "box":
        radius = plugin.float("radius", 0.5)
        imp.settings_values.update(filter="box", filter_radius=radius)
    elif plugin.type == "tent":
        imp.settings_values.update(filter="tent", filter_radius=plugin.float("radius", 1.0))
    else:
        stddev = plugin.float("stddev", 0.5)
        imp.settings_values.update(filter="gaussian", filter_radius=3 * stddev)
        imp.warn(
            plugin.node,
            "Mitsuba's gaussian filter reaches 4 stddev, fiiRay's 3 (sigma = radius / 3): "
            "the images differ slightly at edges",
        )
    plugin.finish(("radius", "stddev"))


def _sampler(imp: MitsubaImporter, sensor: Plugin) -> None:
    samplers = sensor.nested("sampler")
    if len(samplers) > 1:
        raise samplers[1].error("a sensor takes one sampler")
    if not samplers:
        imp.settings_values.update(spp=4, sampler="independent")
        return
    plugin = Plugin(samplers[0], imp.resolve)
    if plugin.type not in _SAMPLERS:
        raise plugin.node.error(
            f"unknown sampler '{plugin.type}'; fiiRay imports: {', '.join(_SAMPLERS)}"
        )
    spp = plugin.integer("sample_count", 4)
    if not 1 <= spp <= MAX_SAMPLES:
        raise (plugin.property_node("sample_count") or plugin.node).error(
            f"sample_count is {spp}; it must be between 1 and {MAX_SAMPLES}"
        )
    seed = plugin.integer("seed", 0)
    if not 0 <= seed < 2**64:
        raise plugin.node.error("seed must be between 0 and 2^64 - 1")
    plugin.ignore("jitter", "scramble_type", "strength")
    plugin.finish(("sample_count", "seed", "jitter", "scramble_type", "strength"))
    sampler = "independent" if plugin.type == "independent" else "sobol"
    imp.settings_values.update(spp=spp, seed=seed, sampler=sampler)


def vertical_fov(plugin: Plugin, width: int, height: int) -> float:
    aspect = width / height
    if plugin.has("fov"):
        if plugin.has("focal_length"):
            raise plugin.node.error("give fov or focal_length, not both")
        fov = plugin.float("fov", 0.0)
        axis = plugin.choice("fov_axis", "x", ("x", "y", "diagonal", "smaller", "larger"))
    else:
        text = plugin.string("focal_length", "50mm") or "50mm"
        match = re.fullmatch(r"\s*([0-9.eE+-]+)\s*mm\s*", text)
        if match is None:
            node = plugin.property_node("focal_length") or plugin.node
            raise node.error(f"focal_length '{text}' is not like '50mm'")
        # Mitsuba reads a focal length against the diagonal of a 36 x 24 mm film.
        fov = math.degrees(2 * math.atan(math.hypot(36.0, 24.0) / (2 * float(match.group(1)))))
        axis = "diagonal"
    if not 0 < fov < 180:
        raise plugin.node.error(f"the field of view is {fov:g} degrees; it must be in (0, 180)")
    if axis == "smaller":
        axis = "x" if width < height else "y"
    elif axis == "larger":
        axis = "x" if width > height else "y"
    half = math.tan(math.radians(fov) / 2)
    if axis == "x":
        half /= aspect
    elif axis == "diagonal":
        half *= height / math.hypot(width, height)
    return math.degrees(2 * math.atan(half))


def _frame(plugin: Plugin, *, orthographic: bool) -> tuple[dict[str, tuple[float, ...]], float]:
    """fiiRay's pos, lookAt, up from to_world, and the to_world scale along camera y."""
    m = plugin.transform("to_world")
    c0, c1, c2 = (m[:3, k] for k in range(3))
    n0, n1, n2 = (float(np.linalg.norm(c)) for c in (c0, c1, c2))
    node = plugin.property_node("to_world") or plugin.node
    if not (n0 > 0 and n1 > 0 and n2 > 0) or not np.isfinite(m).all():
        raise node.error("the sensor's to_world is singular or not finite")
    cosines = (abs(c0 @ c1) / (n0 * n1), abs(c1 @ c2) / (n1 * n2), abs(c0 @ c2) / (n0 * n2))
    if max(cosines) > 1e-5:
        raise node.error("the sensor's to_world shears the view; fiiRay cameras cannot")
    if abs(n0 - n1) > 1e-6 * max(n0, n1) or (not orthographic and abs(n1 - n2) > 1e-6 * n1):
        raise node.error(
            "the sensor's to_world scales its axes differently (a stretched image); fiiRay "
            "cameras have square pixels"
        )
    if np.linalg.det(m[:3, :3]) < 0:
        raise node.error(
            "the sensor's to_world mirrors the image (a negative scale); fiiRay cameras cannot: "
            "mirror the scene instead"
        )
    pos = m[:3, 3]
    direction = c2 / n2
    return {
        "pos": tuple(float(v) for v in pos),
        "lookAt": tuple(float(v) for v in pos + direction),
        "up": tuple(float(v) for v in c1 / n1),
    }, n1


def import_sensor(imp: MitsubaImporter, node: Node | None, root: Node) -> CameraSpec:
    if node is None:
        raise root.error(
            "the scene has no <sensor>; add a perspective sensor (fiiRay does not guess a view)"
        )
    plugin = Plugin(node, imp.resolve)
    kind = plugin.type
    if kind not in SENSOR_TYPES:
        raise node.error(
            f"the sensor type '{kind}' is not supported; fiiRay imports: {', '.join(SENSOR_TYPES)}"
        )
    width, height = _film(imp, plugin)
    _sampler(imp, plugin)
    for clip in ("near_clip", "far_clip"):
        if plugin.has(clip):
            plugin.float(clip, 0.0)
            imp.warn(
                plugin.property_node(clip),
                f"{clip} is dropped: fiiRay cameras have no clipping planes (the image differs "
                "only where geometry lies nearer than near_clip or beyond far_clip)",
            )
    for offset in ("principal_point_offset_x", "principal_point_offset_y"):
        if plugin.float(offset, 0.0) != 0.0:
            raise node.error(f"{offset} is not supported by fiiRay; remove it")
    frame, scale = _frame(plugin, orthographic=kind == "orthographic")
    params: dict[str, object] = dict(frame)
    reads = [
        "to_world",
        "near_clip",
        "far_clip",
        "film",
        "sampler",
        "principal_point_offset_x",
        "principal_point_offset_y",
    ]
    if kind == "orthographic":
        params["scale"] = scale * height / width
        native = "orthographic"
    else:
        params["fov"] = vertical_fov(plugin, width, height)
        reads += ["fov", "fov_axis", "focal_length"]
        native = "pinhole"
        if kind == "thinlens":
            radius = plugin.float("aperture_radius", 1.0)
            focus = plugin.float("focus_distance", 0.0)
            if not (radius > 0 and focus > 0):
                raise node.error("a thinlens needs aperture_radius > 0 and focus_distance > 0")
            params.update(focusDistance=focus, focalLength=2 * radius, fstop=1.0)
            reads += ["aperture_radius", "focus_distance"]
            native = "thinlens"
    plugin.ignore("srf")
    plugin.finish(reads)
    return CameraSpec(native, params, Origin(node.file, node.where()))


def import_integrator(imp: MitsubaImporter, node: Node | None) -> None:
    if node is None:
        imp.settings_values.update(integrator="path", max_depth=-1)
        return
    plugin = Plugin(node, imp.resolve)
    while plugin.type == "moment":
        inner = plugin.nested("integrator")
        plugin.finish(())
        if len(inner) != 1:
            raise plugin.node.error("a moment integrator wraps one integrator")
        plugin = Plugin(inner[0], imp.resolve)
    kind = plugin.type
    if kind not in INTEGRATOR_TYPES:
        raise plugin.node.error(
            f"the integrator '{kind}' is not supported; fiiRay imports: "
            f"{', '.join(INTEGRATOR_TYPES)}"
        )
    if plugin.boolean("hide_emitters", False):
        raise plugin.node.error("hide_emitters is not supported by fiiRay; remove it")
    if kind == "direct":
        plugin.ignore("emitter_samples", "bsdf_samples", "shading_samples")
        plugin.finish(("hide_emitters", "emitter_samples", "bsdf_samples", "shading_samples"))
        imp.settings_values.update(integrator="path", max_depth=2)
        return
    max_depth = plugin.integer("max_depth", -1)
    if max_depth == 0 or max_depth < -1:
        raise (plugin.property_node("max_depth") or plugin.node).error(
            f"max_depth {max_depth}: fiiRay renders max_depth -1 (unbounded) or >= 1"
        )
    plugin.ignore("rr_depth", "samples_per_pass")
    plugin.finish(("max_depth", "rr_depth", "hide_emitters", "samples_per_pass"))
    imp.settings_values.update(
        integrator="light" if kind == "ptracer" else "path", max_depth=min(max_depth, 1024)
    )

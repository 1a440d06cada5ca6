"""Convert a parsed fiiRay scene to LuxCoreRender scene and render-config properties.

As with the Mitsuba converter, only what both express exactly is converted; anything else raises
:class:`UnsupportedFeature`. LuxCore is driven in a subprocess (``bench.peers.luxcore_render``):
its wheel replaces the allocator with TBB's when imported, which aborts a process that already
holds memory from other native libraries (OpenImageIO, fiiRay). The converter therefore only
writes files: one PLY per mesh instance (world-space positions) and a properties text.

fiiRay -> LuxCore:

- mesh instance -> ``mesh`` shape from a PLY with the instance transform baked in;
- ``diffuse`` (color) -> ``matte`` (kd); LuxCore's matte reflects on both sides, like fiiRay's;
- ``perfectSpecular`` (color) -> ``mirror`` (kr);
- ``glass`` (color, ior) -> ``glass``: kr 1, kt = the tint (fiiRay tints refraction only),
  interiorior = ior, exteriorior = 1;
- one-sided ``emitter`` (radiance) -> black ``matte`` with ``emission`` = radiance, gain 1,
  power and efficacy 0 (so the radiance is taken as given) and no normalisation by colour;
- constant environment -> ``constantinfinite`` light;
- ``pinhole`` camera -> ``perspective`` with the same look-at; LuxCore's field of view spans the
  image's longer side (measured on the 4:3 scenes), fiiRay's the height, so landscape images
  convert the angle;
- box filter, independent sampler -> film filter ``NONE`` (each sample counts in its pixel) and
  the ``RANDOM`` sampler;
- max_depth -> ``path.pathdepth.total`` (and the diffuse, glossy and specular limits) with the
  convention checked by ``bench.peers.agreement --depth-check``; Russian roulette from depth 3,
  no radiance clamping.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from plyfile import PlyData, PlyElement

from bench.peers.mitsuba_scene import FIIRAY_RR_DEPTH, UnsupportedFeature
from fiiray.scene_loader import SceneDescription

__all__ = ["ENGINES", "write_luxcore_scene"]

# fiiRay integrator whose estimate each LuxCore engine is compared with.
ENGINES = ("PATHCPU", "BIDIRCPU")


def _triple(value: Any) -> str:
    return " ".join(f"{float(c):.9g}" for c in value)


def _material(name: str, spec: Any) -> list[str]:
    p = spec.params
    key = f"scene.materials.{name}"
    if spec.type == "diffuse":
        return [f"{key}.type = matte", f"{key}.kd = {_triple(p.get('color', (0.8,) * 3))}"]
    if spec.type == "perfectSpecular":
        return [f"{key}.type = mirror", f"{key}.kr = {_triple(p.get('color', (1.0,) * 3))}"]
    if spec.type == "glass":
        return [
            f"{key}.type = glass",
            f"{key}.kr = 1 1 1",
            f"{key}.kt = {_triple(p.get('color', (1.0,) * 3))}",
            f"{key}.interiorior = {float(p.get('ior', 1.5)):.9g}",
            f"{key}.exteriorior = 1",
        ]
    if spec.type == "emitter":
        if p.get("twoSided", False):
            raise UnsupportedFeature(f"emitter '{spec.name}' is two-sided; only one-sided converts")
        return [
            f"{key}.type = matte",
            f"{key}.kd = 0 0 0",
            f"{key}.emission = {_triple(p.get('radiance', (1.0,) * 3))}",
            f"{key}.emission.gain = 1 1 1",
            f"{key}.emission.power = 0",
            f"{key}.emission.efficency = 0",
            f"{key}.emission.normalizebycolor = 0",
        ]
    raise UnsupportedFeature(
        f"material '{spec.name}' of type '{spec.type}' has no exact LuxCore counterpart in this "
        "converter (supported: diffuse, perfectSpecular, glass, one-sided emitter)"
    )


def _write_ply(path: Path, mesh: Any, transform: np.ndarray) -> None:
    m = np.asarray(transform, dtype=np.float64)
    positions = mesh.positions.astype(np.float64) @ m[:3, :3].T + m[:3, 3]
    fields = [("x", "f4"), ("y", "f4"), ("z", "f4")]
    columns = [positions[:, 0], positions[:, 1], positions[:, 2]]
    if mesh.normals is not None:
        normals = mesh.normals.astype(np.float64) @ np.linalg.inv(m[:3, :3])
        normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-30)
        fields += [("nx", "f4"), ("ny", "f4"), ("nz", "f4")]
        columns += [normals[:, 0], normals[:, 1], normals[:, 2]]
    vertices = np.empty(len(positions), dtype=fields)
    for (name, _), column in zip(fields, columns, strict=True):
        vertices[name] = column
    faces = np.empty(mesh.triangle_count, dtype=[("vertex_indices", "i4", (3,))])
    faces["vertex_indices"] = mesh.indices.reshape(-1, 3).astype(np.int32)
    PlyData([PlyElement.describe(vertices, "vertex"), PlyElement.describe(faces, "face")]).write(
        str(path)
    )


def _camera(description: SceneDescription, width: int, height: int) -> list[str]:
    camera = description.camera
    if camera.type != "pinhole":
        raise UnsupportedFeature(f"camera type '{camera.type}'; only pinhole converts")
    p = camera.params
    fov = float(p.get("fov", 45.0))
    if width > height:  # LuxCore's angle spans the longer side, here the width
        half = math.atan(math.tan(math.radians(fov) / 2) * width / height)
        fov = math.degrees(2 * half)
    return [
        "scene.camera.type = perspective",
        f"scene.camera.lookat.orig = {_triple(p['pos'])}",
        f"scene.camera.lookat.target = {_triple(p['lookAt'])}",
        f"scene.camera.up = {_triple(p['up'])}",
        f"scene.camera.fieldofview = {fov:.9g}",
    ]


def write_luxcore_scene(
    description: SceneDescription,
    folder: Path,
    *,
    width: int,
    height: int,
    max_depth: int,
    engine: str = "PATHCPU",
    threads: int = 2,
) -> Path:
    """Write ``folder``/scene.scn (scene), ``folder``/render.cfg (render config) and the PLY
    files they name; returns the config's path. ``bench.peers.luxcore_render`` renders it."""
    if engine not in ENGINES:
        raise ValueError(f"engine {engine!r} is not one of {', '.join(ENGINES)}")
    if max_depth < 1:
        raise UnsupportedFeature("unbounded max_depth; LuxCore needs a finite path depth")
    folder.mkdir(parents=True, exist_ok=True)
    scene: list[str] = _camera(description, width, height)
    used: set[str] = set()
    for number, instance in enumerate(description.instances):
        mesh = description.meshes[instance.mesh].mesh
        if mesh.triangle_count == 0:
            continue
        material = f"m{sorted(description.materials).index(instance.material)}"
        if material not in used:
            scene += _material(material, description.materials[instance.material])
            used.add(material)
        ply = folder / f"shape{number:04d}.ply"
        _write_ply(ply, mesh, instance.transform)
        scene += [
            f"scene.shapes.s{number}.type = mesh",
            f'scene.shapes.s{number}.ply = "{ply.name}"',
            f"scene.objects.o{number}.shape = s{number}",
            f"scene.objects.o{number}.material = {material}",
        ]
    if any(c > 0 for c in description.environment):
        scene += [
            "scene.lights.environment.type = constantinfinite",
            f"scene.lights.environment.color = {_triple(description.environment)}",
            "scene.lights.environment.gain = 1 1 1",
        ]
    (folder / "scene.scn").write_text("\n".join(scene) + "\n")
    config = [
        f"renderengine.type = {engine}",
        "sampler.type = RANDOM",
        'scene.file = "scene.scn"',
        f"film.width = {width}",
        f"film.height = {height}",
        "film.filter.type = NONE",
        f"native.threads.count = {threads}",
        f"path.pathdepth.total = {max_depth}",
        f"path.pathdepth.diffuse = {max_depth}",
        f"path.pathdepth.glossy = {max_depth}",
        f"path.pathdepth.specular = {max_depth}",
        f"path.maxdepth = {max_depth}",
        f"light.maxdepth = {max_depth}",
        f"path.russianroulette.depth = {FIIRAY_RR_DEPTH}",
        "path.clamping.variance.maxvalue = 0",
        "path.forceblackbackground.enable = 0",
    ]
    path = folder / "render.cfg"
    path.write_text("\n".join(config) + "\n")
    return path

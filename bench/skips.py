"""(e) What the feature checks save: work skipped when a scene does not use a feature.

1. Instances: an identity instance is traced without transforming the ray; a translated or a
   general (rotated, scaled) instance of the same mesh pays for two transforms per instance
   visit. Same mesh, same rays (moved along with the instance so every ray sees the same
   geometry), so the difference is the transform cost alone.
2. Lights: a scene lit only by the environment has no emitters, so `path` can skip light
   sampling; the same scene with one tiny emitter far away (adding almost nothing to the image)
   pays for a light sample and a shadow ray per bounce.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from bench import meshes
from bench.config import BenchConfig, Section
from bench.rays import incoherent_rays
from bench.report import table
from bench.timing import best_of
from bench.tracers import FiirayTracer, disagreement


def _rotation_scale() -> np.ndarray:
    a = math.radians(30.0)
    c, s = math.cos(a), math.sin(a)
    m = np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], np.float64)
    m[:3, :3] *= 1.5
    m[:3, 3] = (3.0, -1.0, 2.0)
    return m


def _instance_rows(cfg: BenchConfig) -> list[list[object]]:
    mesh = meshes.sphere(20_000 if cfg.quick else 200_000)
    rng = np.random.default_rng(cfg.seed)
    o, d = incoherent_rays(mesh, 50_000 if cfg.quick else 1_000_000, rng)
    translate = np.eye(4)
    translate[:3, 3] = (3.0, -1.0, 2.0)
    cases = {"identity": np.eye(4), "translated": translate, "rotated + scaled": _rotation_scale()}
    rows: list[list[object]] = []
    base: tuple[Any, float] | None = None
    for name, m in cases.items():
        tracer = FiirayTracer(mesh, transform=m)
        # Move the rays with the instance; the direction is not renormalised, so t (in units of
        # the direction's length) is the same as for the identity case.
        wo = (o.astype(np.float64) @ m[:3, :3].T + m[:3, 3]).astype(np.float32)
        wd = (d.astype(np.float64) @ m[:3, :3].T).astype(np.float32)
        hits, t = best_of(cfg.repeats, tracer.prepare(wo, wd, 1), warmup=True)
        rate = len(o) / t.seconds / 1e6
        if base is None:
            base = (hits, rate)
        lo, hi = mesh.bounds()
        differ = disagreement(hits, base[0], rel_tol=1e-3, scale=float(np.linalg.norm(hi - lo)))
        rows.append([name, rate, rate / base[1], f"{differ.beyond_precision:.1e}"])
    return rows


def _light_scene(far_emitter: bool) -> Any:
    from fiiray import _native

    b = _native.SceneBuilder()
    floor = np.array([[-5, -5, 0], [5, -5, 0], [5, 5, 0], [-5, 5, 0]], np.float32)
    quad = np.array([[0, 1, 2], [0, 2, 3]], np.uint32)
    ball = meshes.sphere(2_000)
    diffuse = b.add_material("diffuse", {"color": (0.6, 0.6, 0.6)})
    b.add_instance(b.add_mesh(floor, quad), np.eye(4), diffuse)
    lift = np.eye(4)
    lift[2, 3] = 1.0
    b.add_instance(b.add_mesh(ball.positions, ball.indices), lift, diffuse)
    if far_emitter:
        # A 10 cm square 1 km up, facing down: 1e-8 sr, invisible in the image.
        tiny = np.array([[-0.05, -0.05, 0], [0.05, -0.05, 0], [0.05, 0.05, 0], [-0.05, 0.05, 0]])
        emitter = b.add_material("emitter", {"radiance": (1.0, 1.0, 1.0)})
        up = np.eye(4)
        up[2, 3] = 1000.0
        b.add_instance(b.add_mesh(tiny.astype(np.float32), quad[:, ::-1].copy()), up, emitter)
    b.set_camera("pinhole", {"pos": (0, -6, 3), "lookAt": (0, 0, 0.8), "up": (0, 0, 1)})
    b.set_environment((0.5, 0.6, 0.8))
    return b.build()


def _light_rows(cfg: BenchConfig) -> list[list[object]]:
    from fiiray.render import render_chunk

    size = 32 if cfg.quick else 128
    spp = 4 if cfg.quick else 64
    rows: list[list[object]] = []
    images = {}
    base = None
    settings = {"width": size, "height": size, "integrator": "path", "max_depth": 8}
    for name, far in (("environment only", False), ("+ tiny emitter 1 km away", True)):
        scene = _light_scene(far)
        buf, t = best_of(
            cfg.repeats,
            lambda s=scene: render_chunk(s, settings, samples=(0, spp), seed=3),
            warmup=True,
        )
        images[name] = buf.image()
        ms_per_spp = t.seconds * 1e3 / spp
        base = base or ms_per_spp
        features = ", ".join(scene.info()["features"]) or "none"
        rows.append([name, features, ms_per_spp, ms_per_spp / base])
    a, b = images.values()
    rel = float(abs(b.mean() - a.mean()) / max(a.mean(), 1e-12))
    rows[0].append("-")
    rows[1].append(f"{rel:.1e}")
    return rows


def run(cfg: BenchConfig) -> Section:
    inst = _instance_rows(cfg)
    light = _light_rows(cfg)
    body = [
        "**Instance transforms** (incoherent rays, 1 thread; 'differ' compares each case's hits "
        "with the identity case at 1e-3 relative, as transformed rays round differently):",
        "",
        table(["instance", "Mrays/s", "relative to identity", "differ"], inst),
        "",
        "**Light sampling** (`path`, max depth 8, all cores, same seed; 'mean difference' is "
        "the relative difference of the two image means: the emitter adds ~1e-8 of the light, "
        "so what remains is noise, as light sampling consumes different random numbers):",
        "",
        table(["scene", "features", "ms per spp", "relative", "mean difference"], light),
    ]
    return Section("(e) What skipped features save", "\n".join(body))

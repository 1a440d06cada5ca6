"""(i) Lights: light selection by the light BVH against power-proportional selection.

1. The many-lights room (scenes/many-lights: 120 coloured ceiling panels, each an area light):
   `path` with `light_sampler=bvh` and `=power`, side by side, each at the same samples per
   pixel over several seeds; relMSE against a reference rendered with other seeds, and relMSE
   times render time (the inverse of efficiency: their ratio is the ratio of relMSE at equal
   time, as relMSE falls as 1 / time).
2. The light BVH's build time for 10^5 emissive triangles: building a scene whose mesh emits,
   less building the same scene with the mesh not emitting (one light per triangle plus the
   tree over them).
3. What the BVH costs where it cannot help: `path` samples per second on the Cornell box (one
   quad light), BVH against power selection, interleaved runs.
"""

from __future__ import annotations

import time

import numpy as np

from bench import meshes
from bench.config import BenchConfig, Section
from bench.report import new_figure, save_figure, table
from fiiray import _native, load_scene


def _render(scene: object, settings: dict, spp: int, seed: int) -> tuple[np.ndarray, float]:
    started = time.perf_counter()
    w, h = settings["width"], settings["height"]
    c = _native.render_chunk(scene, settings, (0, 0, w, h), (0, spp), seed=seed)
    return c["radiance"] / c["weight"][..., None], time.perf_counter() - started


def _rel_mse(image: np.ndarray, reference: np.ndarray) -> float:
    return float(np.mean((image - reference) ** 2 / (reference**2 + 1e-2)))


def _many_lights(cfg: BenchConfig) -> tuple[str, list[list[object]], dict[str, list[float]]]:
    scene = load_scene(cfg.repo_root / "scenes" / "many-lights" / "many-lights.xml").native
    w, h = (64, 48) if cfg.quick else (160, 120)
    base = {"width": w, "height": h, "max_depth": 4, "integrator": "path", "filter": "box"}
    ref_spp = 64 if cfg.quick else 4096
    reference, ref_seconds = _render(scene, {**base, "light_sampler": "bvh"}, ref_spp, 1000)
    spp, seeds = (4, 2) if cfg.quick else (16, 4)
    rows: list[list[object]] = []
    per: dict[str, list[float]] = {}
    for name in ("power", "bvh"):
        errors, seconds = [], []
        for seed in range(seeds):
            image, t = _render(scene, {**base, "light_sampler": name}, spp, seed)
            errors.append(_rel_mse(image, reference))
            seconds.append(t)
        e, t = float(np.mean(errors)), float(np.mean(seconds))
        per[name] = [e, t, e * t]
        rows.append([name, spp, t, e, e * t])
    ratio = per["bvh"][2] / per["power"][2]
    rows.append(
        ["bvh / power", "", per["bvh"][1] / per["power"][1], per["bvh"][0] / per["power"][0], ratio]
    )
    note = (
        f"{w}x{h}, max depth 4, reference {ref_spp} spp with the BVH ({ref_seconds:.0f} s); "
        f"relMSE at equal time, BVH / power: **{ratio:.2f}** (target <= 0.5)"
    )
    return note, rows, per


def _build_time(cfg: BenchConfig) -> list[list[object]]:
    triangles = 20_000 if cfg.quick else 100_000
    mesh = meshes.sphere(triangles)
    rows = []
    for emits in (False, True):
        b = _native.SceneBuilder()
        b.set_camera("pinhole", {"pos": (0, 0, 5), "lookAt": (0, 0, 0), "up": (0, 1, 0)})
        kind, params = ("emitter", {"radiance": (1, 1, 1)}) if emits else ("diffuse", {})
        m = b.add_mesh(mesh.positions, mesh.indices)
        b.add_instance(m, np.eye(4), b.add_material(kind, params))
        best = np.inf
        for _ in range(cfg.repeats):
            started = time.perf_counter()
            scene = b.build(threads=0)
            best = min(best, time.perf_counter() - started)
        rows.append(
            [
                f"{mesh.indices.shape[0]:,} triangles, {'emissive' if emits else 'not emissive'}",
                best,
                scene.info()["memory_bytes"] / 2**20,
            ]
        )
    rows.append(
        ["light BVH and lights (difference)", rows[1][1] - rows[0][1], rows[1][2] - rows[0][2]]
    )
    return rows


def _cornell_rate(cfg: BenchConfig) -> list[list[object]]:
    scene = load_scene(cfg.repo_root / "scenes" / "cornell-box" / "cornell-box.xml").native
    w = 64 if cfg.quick else 256
    base = {"width": w, "height": w, "max_depth": 8, "integrator": "path", "filter": "box"}
    spp = 2 if cfg.quick else 16
    best = {"bvh": np.inf, "power": np.inf}
    # Each order as often as the other: the first of a pair tends to run slower.
    for rep in range(2 * cfg.repeats):
        for name in ("bvh", "power") if rep % 2 == 0 else ("power", "bvh"):
            _, t = _render(scene, {**base, "light_sampler": name}, spp, 1)
            best[name] = min(best[name], t)
    rate = {name: w * w * spp / t / 1e6 for name, t in best.items()}
    return [
        ["power", rate["power"]],
        ["bvh", rate["bvh"]],
        ["bvh / power", rate["bvh"] / rate["power"]],
    ]


def run(cfg: BenchConfig) -> Section:
    note, rows, per = _many_lights(cfg)
    build_rows = _build_time(cfg)
    cornell_rows = _cornell_rate(cfg)
    fig, ax = new_figure(5, 3.2)
    names = list(per)
    ax.bar(names, [per[n][2] for n in names], color=["#999999", "#3366aa"])
    ax.set_ylabel("relMSE x seconds (lower is better)")
    ax.set_title("many-lights room: light selection")
    plot = save_figure(fig, cfg.results_dir / "lights.png")
    markdown = "\n\n".join(
        [
            note,
            table(["light sampler", "spp", "seconds", "relMSE", "relMSE x seconds"], rows),
            table(["scene build", "seconds", "memory MiB"], build_rows),
            "Cornell box, 256x256, path, max depth 8 (best of the interleaved runs):",
            table(["light sampler", "Msamples/s"], cornell_rows),
        ]
    )
    return Section("(i) Lights: light BVH vs power selection", markdown, plots=[plot])

"""(b) Scene build time and memory per triangle.

add_mesh (copy, validation and the per-mesh BVH) and SceneBuilder.build (top-level BVH over the
instances, lights) are timed separately, both with the same thread count; their sum is the cost
a user sees. Embree's build of the same mesh is given for scale.
"""

from __future__ import annotations

import gc
import time
from pathlib import Path
from typing import Any

import numpy as np
import psutil

from bench import meshes
from bench.config import BenchConfig, Section
from bench.meshes import Mesh
from bench.report import new_figure, save_figure, table
from bench.tracers import EmbreeTracer


def _build(mesh: Mesh, threads: int) -> tuple[Any, float, float]:
    """(scene, add_mesh seconds, build seconds) for the mesh as one identity instance."""
    from fiiray import _native

    builder = _native.SceneBuilder()
    t0 = time.perf_counter()
    mesh_id = builder.add_mesh(mesh.positions, mesh.indices, threads=threads)
    t1 = time.perf_counter()
    builder.add_instance(mesh_id, np.eye(4), builder.add_material("diffuse", {}))
    t2 = time.perf_counter()
    scene = builder.build(threads=threads)
    t3 = time.perf_counter()
    return scene, t1 - t0, t3 - t2


def _rss_delta(mesh: Mesh) -> tuple[int, int]:
    """(memory_bytes reported by the scene, growth of the process RSS while it is alive)."""
    process = psutil.Process()
    gc.collect()
    before = process.memory_info().rss
    scene, _, _ = _build(mesh, threads=2)
    gc.collect()  # the builder and its copies are gone once _build returns
    after = process.memory_info().rss
    reported = int(scene.info()["memory_bytes"])
    del scene
    gc.collect()
    return reported, after - before


def run(cfg: BenchConfig) -> Section:
    sizes = [20_000, 100_000] if cfg.quick else [100_000, 1_000_000]
    rows: list[list[object]] = []
    plot_rows: list[tuple[str, float, float, float]] = []
    for mesh in meshes.generated(sizes, cfg.seed):
        mtri = mesh.triangles / 1e6
        # Memory first, in a process state as close to fresh as this run can offer.
        reported, rss = _rss_delta(mesh)
        best: dict[int, tuple[float, float]] = {}
        for threads in (1, 2):
            runs = []
            for _ in range(cfg.repeats):
                scene, add_s, build_s = _build(mesh, threads)
                del scene
                runs.append((add_s + build_s, add_s, build_s))
            _, add_s, build_s = min(runs)
            best[threads] = (add_s, build_s)
        embree_s = min(EmbreeTracer(mesh).build_seconds for _ in range(cfg.repeats))
        add2, build2 = best[2]
        total1 = sum(best[1])
        rows.append(
            [
                mesh.name,
                mesh.triangles,
                add2 * 1e3 / mtri,
                build2 * 1e3 / mtri,
                (add2 + build2) * 1e3 / mtri,
                total1 * 1e3 / mtri,
                total1 / (add2 + build2),
                embree_s * 1e3 / mtri,
                reported / mesh.triangles,
                rss / mesh.triangles,
            ]
        )
        plot_rows.append(
            (mesh.name, (add2 + build2) * 1e3 / mtri, total1 * 1e3 / mtri, embree_s * 1e3 / mtri)
        )
    headers = [
        "mesh",
        "triangles",
        "add_mesh ms/Mtri (2T)",
        "build ms/Mtri (2T)",
        "total ms/Mtri (2T)",
        "total ms/Mtri (1T)",
        "speed-up 2T",
        "Embree ms/Mtri",
        "memory_bytes/tri",
        "RSS delta bytes/tri",
    ]
    body = [
        f"Best of {cfg.repeats}. 'memory_bytes/tri' is Scene.info()['memory_bytes'] / triangles; "
        "'RSS delta' is the process resident-size growth while the scene is alive (after the "
        "builder is freed; it can read low when the allocator reuses memory freed earlier). "
        "Embree: embreex TriangleMesh + first commit, default build quality, its own thread pool.",
        "",
        table(headers, rows),
    ]
    return Section("(b) BVH build time and memory", "\n".join(body), [_plot(cfg, plot_rows)])


def _plot(cfg: BenchConfig, rows: list[tuple[str, float, float, float]]) -> Path:
    fig, ax = new_figure(8.0, 4.0)
    x = np.arange(len(rows))
    for j, label in enumerate(["fiiRay 2T", "fiiRay 1T", "Embree"]):
        ax.bar(x + (j - 1) * 0.27, [r[j + 1] for r in rows], 0.27, label=label)
    ax.set_xticks(x, [r[0] for r in rows], rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("build time, ms per million triangles")
    ax.legend(fontsize=8)
    return save_figure(fig, cfg.results_dir / "build.png")

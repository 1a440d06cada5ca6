"""(a) Ray throughput of fiiRay against Embree on the same meshes and the same rays.

Two ray sets per mesh: incoherent rays (origins uniform in the mesh bounds, directions uniform on
the sphere), the hard case for any BVH, and primary rays of a pinhole camera looking at the mesh.
Hit distances are compared ray by ray, so a fast but wrong traversal cannot look good.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from bench import meshes
from bench.config import BenchConfig, Section
from bench.meshes import Mesh
from bench.report import new_figure, save_figure, table
from bench.timing import best_of
from bench.tracers import EmbreeTracer, FiirayTracer, disagreement

THREADS = (1, 2)


def incoherent_rays(mesh: Mesh, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = mesh.bounds()
    origins = rng.uniform(lo, hi, (n, 3)).astype(np.float32)
    d = rng.standard_normal((n, 3))
    directions = (d / np.linalg.norm(d, axis=1, keepdims=True)).astype(np.float32)
    return origins, directions


def camera_rays(
    mesh: Mesh, width: int, height: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Pinhole camera outside the bounds, looking at their centre, mesh filling the view."""
    lo, hi = (b.astype(np.float64) for b in mesh.bounds())
    centre, radius = (lo + hi) / 2, float(np.linalg.norm(hi - lo)) / 2
    fov = math.radians(45.0)
    view = np.array([0.6, -0.8, 0.45])
    view /= np.linalg.norm(view)
    eye = centre + view * radius / math.sin(fov / 2)
    forward = (centre - eye) / np.linalg.norm(centre - eye)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    # Jittered pixel positions, row 0 at the top as in fiiRay's images.
    px = (np.arange(width)[None, :] + rng.uniform(size=(height, width))) / width * 2 - 1
    py = 1 - (np.arange(height)[:, None] + rng.uniform(size=(height, width))) / height * 2
    half = math.tan(fov / 2)
    d = (
        forward[None, None, :]
        + px[..., None] * half * width / height * right[None, None, :]
        + py[..., None] * half * up[None, None, :]
    ).reshape(-1, 3)
    directions = (d / np.linalg.norm(d, axis=1, keepdims=True)).astype(np.float32)
    origins = np.broadcast_to(eye.astype(np.float32), directions.shape).copy()
    return origins, directions


def _mesh_list(cfg: BenchConfig, notes: list[str]) -> list[Mesh]:
    sizes = [20_000] if cfg.quick else [100_000, 1_000_000]
    found = meshes.generated(sizes, cfg.seed)
    # The instancing scene flattens to tens of millions of triangles: fine for a full run
    # (a few GB, a minute of Embree build), too slow for a smoke run.
    limit = 200_000 if cfg.quick else 30_000_000
    scene_meshes, problems = meshes.scene_meshes(cfg.repo_root / "scenes", limit)
    notes += problems
    return found + scene_meshes


def run(cfg: BenchConfig) -> Section:
    notes: list[str] = []
    rng = np.random.default_rng(cfg.seed)
    n_rays = 50_000 if cfg.quick else 1_000_000
    cam_w, cam_h = (256, 192) if cfg.quick else (1024, 768)
    rows: list[list[object]] = []
    plot_data: dict[str, list[tuple[str, list[float]]]] = {"incoherent": [], "primary": []}
    threading_note = ""
    for mesh in _mesh_list(cfg, notes):
        fii = FiirayTracer(mesh)
        emb = EmbreeTracer(mesh)
        threading_note = fii.threading
        ray_sets = {
            "incoherent": incoherent_rays(mesh, n_rays, rng),
            "primary": camera_rays(mesh, cam_w, cam_h, rng),
        }
        for set_name, (o, d) in ray_sets.items():
            n = len(o)
            rates: dict[tuple[str, int], float] = {}
            cores: dict[tuple[str, int], float] = {}
            hits: dict[str, tuple[np.ndarray, np.ndarray]] = {}
            # Alternate the engines per thread count so that drifting clocks affect both alike.
            for threads in THREADS:
                for tracer in (emb, fii):
                    result, t = best_of(cfg.repeats, tracer.prepare(o, d, threads), warmup=True)
                    rates[tracer.name, threads] = n / t.seconds / 1e6
                    cores[tracer.name, threads] = t.cpu_utilisation
                    hits[tracer.name] = result
            lo, hi = mesh.bounds()
            diagonal = float(np.linalg.norm(hi - lo))
            differ = disagreement(hits["fiiRay"], hits["Embree"], scale=diagonal)
            hit_fraction = float(np.isfinite(hits["Embree"][0]).mean())
            rows.append(
                [
                    mesh.name,
                    mesh.triangles,
                    set_name,
                    hit_fraction,
                    rates["Embree", 1],
                    rates["Embree", 2],
                    rates["fiiRay", 1],
                    rates["fiiRay", 2],
                    rates["fiiRay", 1] / rates["Embree", 1],
                    rates["fiiRay", 2] / rates["Embree", 2],
                    cores["fiiRay", 1],
                    f"{differ.strict:.1e}",
                    f"{differ.beyond_precision:.1e}",
                    f"{differ.prim:.1e}",
                ]
            )
            plot_data[set_name].append(
                (mesh.name, [rates[e, k] for e in ("Embree", "fiiRay") for k in THREADS])
            )
            if differ.beyond_precision > 1e-4:
                notes.append(
                    f"{mesh.name}, {set_name} rays: {differ.beyond_precision:.3%} of rays "
                    "disagree with Embree beyond float precision (hit/miss, or t)"
                )
        if fii.dropped:
            notes.append(f"{mesh.name}: fiiRay dropped {fii.dropped} degenerate triangles")

    headers = [
        "mesh",
        "triangles",
        "rays",
        "hit fraction",
        "Embree 1T Mrays/s",
        "Embree 2T Mrays/s",
        "fiiRay 1T Mrays/s",
        "fiiRay 2T Mrays/s",
        "fiiRay/Embree 1T",
        "fiiRay/Embree 2T",
        "fiiRay 1T cores busy",
        "differ (1e-4 rel.)",
        "differ beyond precision",
        "prim differs",
    ]
    body = [
        f"{n_rays:,} incoherent rays and {cam_w}x{cam_h} primary rays per mesh; best of "
        f"{cfg.repeats}. Embree runs through embreex (one rtcIntersect1 per ray from a compiled "
        "loop that releases the GIL; 2 threads = the rays split over 2 Python threads, so it is "
        "a lower bound on Embree, which has faster packet and stream APIs). fiiRay: "
        f"Scene.intersect ({threading_note}). 'cores busy' is process CPU time / wall time: 1.0 "
        "confirms the 1-thread number used one core (less: the machine was busy). 'differ (1e-4 "
        "rel.)' counts rays where exactly one engine hits or both hit with t differing by more "
        "than 1e-4 relative; 'beyond precision' is the same test with t below 1% of the mesh "
        "diagonal compared absolutely (rays starting on a surface have t of a few float ulps, "
        "where no two engines agree relatively). Hit/miss differences on triangle edges remain "
        "in both: Embree's default (non-robust) triangle test accepts hits marginally outside "
        "a triangle (seen: barycentric v = -1e-7), fiiRay's watertight test does not. "
        "'prim differs' also counts ties and is informational.",
        "",
        table(headers, rows),
    ]
    plot = _plot(cfg, plot_data)
    return Section("(a) Ray throughput vs Embree", "\n".join(body), [plot], notes)


def _plot(cfg: BenchConfig, data: dict[str, list[tuple[str, list[float]]]]) -> Path:
    labels = ["Embree 1T", "Embree 2T", "fiiRay 1T", "fiiRay 2T"]
    fig, axes = new_figure(11.0, 4.5, ncols=2)
    for k, (set_name, entries) in enumerate(data.items()):
        ax = axes[k]
        x = np.arange(len(entries))
        for j, label in enumerate(labels):
            ax.bar(x + (j - 1.5) * 0.2, [e[1][j] for e in entries], 0.2, label=label)
        ax.set_xticks(x, [e[0] for e in entries], rotation=35, ha="right", fontsize=8)
        ax.set_ylabel("Mrays/s")
        ax.set_title(f"{set_name} rays")
        if k == 0:
            ax.legend(fontsize=8)
    return save_figure(fig, cfg.results_dir / "rays.png")

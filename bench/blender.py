"""(k) Blender add-on: export time and bundle size, and fiiRay against Cycles at equal error.

1. Export (through `python -m fiiray_blender export`, the add-on's own timer) of a
   1M-triangle scene (Suzanne subdivided five times) and of 10,000 linked duplicates of a cube:
   seconds and the bundle's bytes.
2. The add-on's diffuse test scene (area, point and spot lamps; 128 x 96) rendered by fiiRay
   (`path`) and by Cycles (CPU) in the same bpy, both on 2 threads, at a ladder of sample
   counts; the error of each is the relMSE against a long Cycles render, and the efficiency is
   1 / (relMSE x seconds). Times include the scene's load / sync, not the process start.
"""

from __future__ import annotations

import os
import re
import subprocess
import time
from pathlib import Path

import numpy as np

import fiiray
from bench.config import BenchConfig, Section
from bench.report import table

SCRIPT = Path(__file__).resolve().parents[1] / "tests" / "blender" / "bpy_scenes.py"


def _bpy(cfg: BenchConfig, *args: object) -> str:
    python = os.environ.get(
        "FIIRAY_BLENDER_PYTHON", str(cfg.repo_root / ".venv-blender" / "bin" / "python")
    )
    env = {**os.environ, "PYTHONPATH": str(cfg.repo_root / "blender")}
    done = subprocess.run(
        [python, *map(str, args)], env=env, capture_output=True, text=True, check=True
    )
    return done.stdout


def _export_rows(cfg: BenchConfig) -> list[list[object]]:
    rows: list[list[object]] = []
    cases = [("1M triangles", "big", ()), ("10,000 instances", "instances", ("--count", 10000))]
    if cfg.quick:
        cases = [("1,000 instances", "instances", ("--count", 1000))]
    for label, name, extra in cases:
        blend = cfg.tmp_dir / f"blender-{name}.blend"
        _bpy(cfg, SCRIPT, "build", name, blend, *extra)
        folder = cfg.tmp_dir / f"blender-{name}"
        out = _bpy(cfg, "-m", "fiiray_blender", "export", blend, "-o", folder)
        match = re.search(r"(\d+) objects, (\d+) meshes, (\d+) triangles .* in ([\d.]+) s", out)
        assert match, out
        size = sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())
        rows.append([label, int(match[1]), int(match[3]), float(match[4]), size / 2**20])
    return rows


def _rel_mse(image: np.ndarray, reference: np.ndarray) -> float:
    return float(np.mean((image - reference) ** 2 / (reference**2 + 1e-2)))


def _render_rows(cfg: BenchConfig) -> list[list[object]]:
    blend = cfg.tmp_dir / "blender-diffuse.blend"
    _bpy(cfg, SCRIPT, "build", "diffuse", blend)
    folder = cfg.tmp_dir / "blender-diffuse"
    _bpy(cfg, "-m", "fiiray_blender", "export", blend, "-o", folder)
    reference_spp = 256 if cfg.quick else 4096
    _bpy(
        cfg,
        SCRIPT,
        "cycles",
        blend,
        cfg.tmp_dir / "cycles-ref.exr",
        "--spp",
        reference_spp,
        "--seed",
        99,
    )
    reference = fiiray.read_image(cfg.tmp_dir / "cycles-ref.exr")[..., :3]
    rows: list[list[object]] = []
    for spp in (16, 64) if cfg.quick else (16, 64, 256):
        start = time.perf_counter()
        scene = fiiray.load_scene(folder / "scene.xml")
        settings = scene.settings.replace(spp=spp, seed=1, threads=2)
        ours = fiiray.render_chunk(scene, settings).image()[..., :3]
        ours_seconds = time.perf_counter() - start
        out = _bpy(
            cfg, SCRIPT, "cycles", blend, cfg.tmp_dir / "cycles.exr", "--spp", spp, "--seed", 1
        )
        cycles_seconds = float(re.search(r"cycles render seconds: ([\d.]+)", out)[1])
        theirs = fiiray.read_image(cfg.tmp_dir / "cycles.exr")[..., :3]
        e_ours, e_theirs = _rel_mse(ours, reference), _rel_mse(theirs, reference)
        ratio = (1 / (e_ours * ours_seconds)) / (1 / (e_theirs * cycles_seconds))
        rows.append([spp, ours_seconds, e_ours, cycles_seconds, e_theirs, ratio])
    return rows


def run(cfg: BenchConfig) -> Section:
    markdown = "\n\n".join(
        [
            table(["scene", "objects", "triangles", "export s", "bundle MiB"], _export_rows(cfg)),
            "Diffuse test scene, 128 x 96, relMSE against a long Cycles render, 2 threads each:",
            table(
                [
                    "spp",
                    "fiiRay s",
                    "fiiRay relMSE",
                    "Cycles s",
                    "Cycles relMSE",
                    "efficiency fiiRay / Cycles",
                ],
                _render_rows(cfg),
            ),
        ]
    )
    return Section("(k) Blender add-on: export, and fiiRay vs Cycles at equal error", markdown)

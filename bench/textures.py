"""(j) Textures: memory per texel, loading a scene with 1 GB of textures, and what untextured
scenes pay.

1. Memory per texel, MIP pyramid included, for 8-bit RGB and RGBA images (kept 8-bit) and a
   float image, from the native texture's own figure.
2. Load time and memory of a scene with about 1 GiB of 8-bit RGBA TIFF textures (4 of
   8192 x 8192; the quick run uses 1024 x 1024): the load runs in a fresh process, which
   reports its peak resident memory and its memory once loaded, against the textures' bytes,
   so a second copy of the texels would show.
3. The Cornell box with its colours as constants against the same colours given by constant
   textures: `path` samples per second, interleaved runs. Untextured materials do no lookups
   (an input holding a constant is one branch); this shows what a lookup costs when there is
   one.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from bench.config import BenchConfig, Section
from bench.report import table
from fiiray import _native, load_scene

MIB = 1 << 20


def _memory_rows() -> list[list[object]]:
    rows: list[list[object]] = []
    side = 2048
    for label, pixels in [
        ("8-bit RGB", np.zeros((side, side, 3), np.uint8)),
        ("8-bit RGBA", np.zeros((side, side, 4), np.uint8)),
        ("float RGB", np.zeros((side, side, 3), np.float32)),
    ]:
        texture = _native.make_texture("image", {}, pixels)
        stored = pixels.itemsize * pixels.shape[2]
        rows.append([label, stored, texture.memory_bytes / side**2])
    return rows


def _write_textures(folder: Path, count: int, side: int) -> None:
    rng = np.random.default_rng(7)
    tile = rng.integers(0, 256, (256, 256, 4), dtype=np.uint8)
    pixels = np.tile(tile, (side // 256, side // 256, 1))
    for i in range(count):
        path = folder / f"t{i}.tif"
        out = oiio.ImageOutput.create(str(path))
        out.open(str(path), oiio.ImageSpec(side, side, 4, "uint8"))
        out.write_image(pixels)
        out.close()
    (folder / "card.obj").write_text(
        "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
        "f 1/1 2/2 3/3\nf 1/1 3/3 4/4\n"
    )
    textures = "".join(f'<texture type="image" name="t{i}" path="t{i}.tif"/>' for i in range(count))
    materials = '<mat type="diffuse" name="m0"><color texture="t0"/></mat>'
    for i in range(1, count):
        materials += (
            f'<mat type="diffuse" name="d{i}"><color texture="t{i}"/></mat>'
            f'<mat type="mix" name="m{i}"><a>m{i - 1}</a><b>d{i}</b></mat>'
        )
    (folder / "scene.xml").write_text(
        f"""<scene version="2"><mesh name="card" path="card.obj"/>
<environment type="constant"><color r="1" g="1" b="1"/></environment>
<camera><pos x="0" y="-5" z="0"/><lookAt x="0" y="0" z="0"/><up x="0" y="0" z="1"/></camera>
<textures>{textures}</textures><materials>{materials}</materials>
<objects><obj name="o"><prim name="card" type="mesh" material="m{count - 1}"/></obj></objects>
</scene>"""
    )


def _resident_bytes() -> int:
    status = Path("/proc/self/status").read_text()
    return int(re.search(r"VmRSS:\s+(\d+) kB", status).group(1)) * 1024  # type: ignore[union-attr]


def _measure_load(scene: Path) -> dict[str, float]:
    """Run in a fresh process: the load's time and memory."""
    import resource

    before = _resident_bytes()
    started = time.perf_counter()
    loaded = load_scene(scene)
    seconds = time.perf_counter() - started
    info = loaded.native.info()
    return {
        "seconds": seconds,
        "texture_bytes": float(info["texture_bytes"]),
        "resident_after": float(_resident_bytes() - before),
        "peak": float(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 - before),
    }


def _load_rows(cfg: BenchConfig) -> tuple[list[list[object]], float]:
    count, side = 4, 1024 if cfg.quick else 8192
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        _write_textures(folder, count, side)
        on_disk = sum(f.stat().st_size for f in folder.glob("*.tif"))
        out = subprocess.run(
            [sys.executable, "-m", "bench.textures", str(folder / "scene.xml")],
            check=True,
            capture_output=True,
            text=True,
        )
    m = json.loads(out.stdout)
    rows = [
        ["texture files (TIFF, compressed)", on_disk / MIB],
        ["texels as stored in the files", count * side * side * 4 / MIB],
        ["native textures (MIP levels included)", m["texture_bytes"] / MIB],
        ["resident memory added by the load", m["resident_after"] / MIB],
        ["peak resident memory during the load", m["peak"] / MIB],
    ]
    return rows, m["seconds"]


def _cornell_rows(cfg: BenchConfig) -> list[list[object]]:
    path = cfg.repo_root / "scenes" / "cornell-box" / "cornell-box.xml"
    text = path.read_text()
    colours = re.findall(r'<color r="([^"]+)" g="([^"]+)" b="([^"]+)"\s*/>', text)
    textures = "".join(
        f'<texture type="constant" name="c{i}"><color r="{r}" g="{g}" b="{b}"/></texture>'
        for i, (r, g, b) in enumerate(colours)
    )
    counter = iter(range(len(colours)))
    textured = re.sub(
        r'<color r="[^"]+" g="[^"]+" b="[^"]+"\s*/>',
        lambda _: f'<color texture="c{next(counter)}"/>',
        text,
    ).replace("</scene>", f"<textures>{textures}</textures></scene>")
    w = 64 if cfg.quick else 256
    spp = 2 if cfg.quick else 16
    settings = {"width": w, "height": w, "max_depth": 8, "integrator": "path", "filter": "box"}
    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / "cornell-box"
        subprocess.run(["cp", "-r", str(path.parent), str(copy)], check=True)
        (copy / "textured.xml").write_text(textured)
        scenes = {
            "constants": load_scene(copy / "cornell-box.xml").native,
            "constant textures": load_scene(copy / "textured.xml").native,
        }
    best = dict.fromkeys(scenes, np.inf)
    for rep in range(2 * cfg.repeats):
        names = list(scenes) if rep % 2 == 0 else list(reversed(scenes))
        for name in names:
            started = time.perf_counter()
            _native.render_chunk(scenes[name], settings, (0, 0, w, w), (0, spp), seed=1)
            best[name] = min(best[name], time.perf_counter() - started)
    rate = {name: w * w * spp / t / 1e6 for name, t in best.items()}
    rows: list[list[object]] = [[name, r] for name, r in rate.items()]
    rows.append(["textures / constants", rate["constant textures"] / rate["constants"]])
    return rows


def run(cfg: BenchConfig) -> Section:
    load_rows, seconds = _load_rows(cfg)
    markdown = "\n\n".join(
        [
            table(["image", "bytes per texel stored", "bytes per texel in memory"], _memory_rows()),
            f"Scene with 4 RGBA 8-bit textures: loaded in {seconds:.2f} s.",
            table(["memory", "MiB"], load_rows),
            "Cornell box, 256x256, path, max depth 8 (best of the interleaved runs):",
            table(["colours given as", "Msamples/s"], _cornell_rows(cfg)),
        ]
    )
    return Section("(j) Textures: memory, load time, cost of a lookup", markdown)


if __name__ == "__main__":
    print(json.dumps(_measure_load(Path(sys.argv[1]))))

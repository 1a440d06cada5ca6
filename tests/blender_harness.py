"""Running Blender (the PyPI `bpy` module, in a virtual environment of its own) from the tests:
building the test scenes, exporting them with the add-on, rendering them with Cycles."""

from __future__ import annotations

import os
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

import fiiray

REPO = Path(__file__).resolve().parents[1]
ADDON = REPO / "blender"
SCENES_SCRIPT = Path(__file__).resolve().parent / "blender" / "bpy_scenes.py"


def bpy_python() -> Path:
    """The Python that has bpy: $FIIRAY_BLENDER_PYTHON, else .venv-blender (scripts/test.sh
    makes it)."""
    path = Path(os.environ.get("FIIRAY_BLENDER_PYTHON", REPO / ".venv-blender" / "bin" / "python"))
    if not path.exists():
        raise AssertionError(
            f"no Python with bpy at {path}: run scripts/test.sh, which installs it"
        )
    return path


def run_bpy(
    *args: str | Path, timeout: float = 600, check: bool = True, env: dict[str, str] | None = None
) -> subprocess.CompletedProcess[str]:
    """Run bpy's Python with the add-on importable (as Blender would find an installed
    extension's package)."""
    environment = {**os.environ, "PYTHONPATH": str(ADDON), **(env or {})}
    done = subprocess.run(
        [str(bpy_python()), *map(str, args)],
        env=environment,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    if check and done.returncode != 0:
        raise AssertionError(
            f"bpy run {args} failed ({done.returncode}):\n{done.stdout}\n{done.stderr}"
        )
    return done


def build(name: str, blend: Path, *extra: str | Path) -> Path:
    run_bpy(SCENES_SCRIPT, "build", name, blend, *extra)
    return blend


def export(
    blend: Path, folder: Path, *extra: str, check: bool = True
) -> subprocess.CompletedProcess[str]:
    return run_bpy("-m", "fiiray_blender", "export", blend, "-o", folder, *extra, check=check)


def headless_render(
    blend: Path, output: Path, *extra: str | Path, check: bool = True
) -> subprocess.CompletedProcess[str]:
    """`python -m fiiray_blender render BLEND -o OUTPUT ...`."""
    return run_bpy("-m", "fiiray_blender", "render", blend, "-o", output, *extra, check=check)


def cycles(blend: Path, output: Path, spp: int, seed: int = 0) -> np.ndarray:
    run_bpy(SCENES_SCRIPT, "cycles", blend, output, "--spp", str(spp), "--seed", str(seed))
    return fiiray.read_image(output)[..., :3]


def render_fiiray(scene_file: Path, spp: int, seed: int = 0) -> np.ndarray:
    scene = fiiray.load_scene(scene_file)
    # A RenderSettings replaces the scene's (a dict from to_native() would keep its spp and seed).
    settings = scene.settings.replace(spp=spp, seed=seed, threads=2)
    return fiiray.render_chunk(scene, settings).image()[..., :3]


def scene_xml(folder: Path) -> ET.Element:
    return ET.parse(folder / "scene.xml").getroot()


def luminance(image: np.ndarray) -> np.ndarray:
    return image @ np.array([0.2126, 0.7152, 0.0722])


def _tiles(image: np.ndarray, size: int) -> np.ndarray:
    """(rows, columns, size * size): the image cut into size × size tiles."""
    h, w = image.shape[0] // size * size, image.shape[1] // size * size
    tiles = image[:h, :w].reshape(h // size, size, w // size, size).swapaxes(1, 2)
    return tiles.reshape(h // size, w // size, size * size)


def block_z_scores(
    a: tuple[np.ndarray, np.ndarray],
    b: tuple[np.ndarray, np.ndarray],
    size: int = 32,
    cell: int = 4,
) -> np.ndarray:
    """z of the difference of size × size block means of two renderers' images, each given as
    two renders with independent seeds. Each renderer's noise is measured from its seeds'
    difference, in cell × cell means: the pixel filter correlates neighbouring pixels, so
    pixels would understate a block's noise, while cells wider than the filter are nearly
    independent."""
    means, variances = [], []
    for first, second in (a, b):
        la, lb = luminance(first), luminance(second)
        means.append((_tiles(la, size).mean(axis=-1) + _tiles(lb, size).mean(axis=-1)) / 2)
        cells = _tiles(la - lb, cell).mean(axis=-1)
        per_block = _tiles(cells, size // cell)
        # A block's mean of two renders: var = var(cell difference) / (4 · cells per block)
        variances.append(per_block.var(axis=-1, ddof=1) / (4 * per_block.shape[-1]))
    return (means[0] - means[1]) / np.sqrt(variances[0] + variances[1] + 1e-30)

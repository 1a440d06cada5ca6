"""One render of an exported scene, locally or on a farm: shared by the render engine (F12)
and the headless `render` command."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from .farm_client import FarmClient
from .render_local import find_fiiray, render_local


@dataclass
class RenderTarget:
    """Where to render: the local fiiray command, or a farm (server URL and API token)."""

    fiiray: str = ""
    farm: str = ""
    token: str = ""
    threads: int = 0


def render_exported(
    scene_file: Path,
    output: Path,
    target: RenderTarget,
    spp: int | None = None,
    name: str = "blender",
    progress: Callable[[float], None] = lambda _: None,
    preview: Callable[[Path], None] = lambda _: None,
    cancelled: Callable[[], bool] = lambda: False,
    preview_seconds: float = 2.0,
) -> None:
    """Render to `output` (.exr); `preview` receives intermediate images from a farm."""
    if not target.farm:
        render_local(
            scene_file, output, find_fiiray(target.fiiray), spp, target.threads, progress, cancelled
        )
        return
    client = FarmClient(target.farm, target.token)
    scene_id = client.upload(scene_file.parent, f"{name}.zip")
    job = client.submit(scene_id, name, spp)
    last_preview = time.monotonic()

    def on_progress(state: dict) -> None:
        nonlocal last_preview
        progress(float(state.get("progress", 0.0)))
        if time.monotonic() - last_preview > preview_seconds and state.get("samples_done", 0) > 0:
            last_preview = time.monotonic()
            partial = output.with_suffix(".preview.exr")
            partial.write_bytes(client.image(job["id"]))
            preview(partial)

    client.follow(job["id"], on_progress, cancelled)
    output.write_bytes(client.image(job["id"]))

"""Rendering an exported scene folder with the local `fiiray` command."""

from __future__ import annotations

import re
import shutil
import subprocess
from collections.abc import Callable
from pathlib import Path

PERCENT = re.compile(r"(\d+(?:\.\d+)?)%")


class RenderError(RuntimeError):
    pass


def find_fiiray(configured: str = "") -> str:
    """The fiiray executable: the configured path, else `fiiray` on PATH."""
    candidate = configured or "fiiray"
    found = shutil.which(candidate)
    if found is None:
        raise RenderError(
            f"cannot find the fiiray command ('{candidate}'): "
            f"install fiiRay and set its path in the "
            f"add-on's preferences (Edit > Preferences > Add-ons > fiiRay)"
        )
    return found


def render_local(
    scene_file: Path,
    output: Path,
    executable: str,
    spp: int | None = None,
    threads: int = 0,
    progress: Callable[[float], None] = lambda _: None,
    cancelled: Callable[[], bool] = lambda: False,
) -> None:
    """Render scene_file to output (.exr or .png); progress gets 0..1; stops when cancelled()."""
    command = [executable, "render", str(scene_file), "-o", str(output), "--threads", str(threads)]
    if spp:
        command += ["--spp", str(spp)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    assert process.stdout is not None
    log: list[str] = []
    chunk = b""
    while True:
        data = process.stdout.read1(4096)  # type: ignore[attr-defined]
        if not data:
            break
        chunk += data
        *pieces, chunk = re.split(rb"[\r\n]", chunk)
        for piece in pieces:
            line = piece.decode(errors="replace")
            match = PERCENT.search(line)
            if match:
                progress(float(match.group(1)) / 100)
            elif line.strip():
                log.append(line)
        if cancelled():
            process.terminate()
            process.wait()
            raise RenderError("cancelled")
    if process.wait() != 0:
        raise RenderError("fiiray render failed:\n" + "\n".join(log[-20:]))

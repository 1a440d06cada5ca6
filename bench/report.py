"""Markdown tables, the machine description and matplotlib setup for bench results."""

from __future__ import annotations

import os
import platform
from collections.abc import Sequence
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path
from typing import Any

import matplotlib

# No display on build machines; Agg renders straight to PNG files.
matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import psutil  # noqa: E402

from bench.config import BenchConfig, Section  # noqa: E402


def table(headers: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    """A GitHub markdown table; floats get 3 significant digits (whole numbers from 100 up)."""

    def cell(v: object) -> str:
        if isinstance(v, float):
            if v != v:  # NaN
                return "-"
            return f"{v:,.0f}" if abs(v) >= 100 else f"{v:.3g}"
        if isinstance(v, int) and not isinstance(v, bool):
            return f"{v:,}"
        return str(v)

    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def _version(package: str) -> str:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return "not installed"


def machine_description() -> str:
    mem = psutil.virtual_memory().total / 2**30
    return (
        f"{_cpu_model()}, {os.cpu_count()} logical cores, {mem:.1f} GiB RAM; "
        f"Python {platform.python_version()}, fiiray {_version('fiiray')}, "
        f"embreex {_version('embreex')}, numpy {_version('numpy')}"
    )


def new_figure(width: float = 7.0, height: float = 4.0, ncols: int = 1) -> tuple[Any, Any]:
    """A figure and its axes (an array of `ncols` axes when ncols > 1)."""
    fig, axes = plt.subplots(1, ncols, figsize=(width, height), dpi=110)
    return fig, axes


def save_figure(fig: Any, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def load_average() -> str:
    """The 1-minute load average: above the core count, other processes competed for the CPU
    and the timings are pessimistic."""
    try:
        return f"{os.getloadavg()[0]:.2f}"
    except OSError:
        return "unknown"


def write_results(
    cfg: BenchConfig,
    sections: Sequence[Section],
    elapsed: float,
    load_before: str,
    name: str = "results.md",
) -> Path:
    now = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    out = [
        "# fiiRay benchmark results",
        "",
        f"Generated {now} by `python -m bench{' --quick' if cfg.quick else ''}` "
        f"in {elapsed:.0f} s.",
        f"Machine: {machine_description()}.",
        f"Load average (1 min) before / after the run: {load_before} / {load_average()} "
        "(more than the core count means other processes competed for the CPU).",
    ]
    if cfg.quick:
        out += ["", "**Quick smoke run: sizes are tiny, the numbers are not meaningful.**"]
    for s in sections:
        out += ["", f"## {s.title}", ""]
        out += [f"**{n}**\n" for n in s.notes]
        out.append(s.markdown.strip())
        for p in s.plots:
            out += ["", f"![{p.stem}]({p.relative_to(cfg.results_dir).as_posix()})"]
    path = cfg.results_dir / name
    path.write_text("\n".join(out) + "\n", encoding="utf-8")
    return path

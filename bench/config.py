"""What every benchmark part receives (BenchConfig) and returns (Section)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path


@dataclass(frozen=True)
class BenchConfig:
    quick: bool  # small sizes for a smoke run; numbers are then not meaningful
    results_dir: Path  # results.md and plots
    tmp_dir: Path  # scratch and caches (gitignored)
    repo_root: Path
    scene: Path | None = None  # scene for the convergence part (default: the Cornell box)
    seed: int = 1

    @property
    def repeats(self) -> int:
        """Timed repetitions per measurement; the best one is reported (least disturbed)."""
        return 1 if self.quick else 3


@dataclass
class Section:
    title: str
    markdown: str  # body: tables and short notes
    plots: list[Path] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)  # problems met while running, shown in bold

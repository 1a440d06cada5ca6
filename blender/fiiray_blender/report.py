"""What an export could not represent exactly: shown in Blender's report and by the CLI."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class ExportReport:
    warnings: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)

    def warn(self, message: str) -> None:
        if message not in self.warnings:
            self.warnings.append(message)

    def error(self, message: str) -> None:
        self.errors.append(message)

"""Paths named by scene files, confined to the scene's root folder.

Both loaders (fiiRay's own format and the Mitsuba importer) open only files that resolve —
following ``..`` and symlinks — to a file inside a *root folder*: by default the folder of the
scene file the user gave, or a folder the caller names (a bundle's root on the render farm, or
the folder holding both a Mitsuba scene and the shared meshes its ``<path>`` points at).
Absolute paths are refused; ``\\`` (from Windows exporters) is read as ``/``.
"""

from __future__ import annotations

from pathlib import Path, PurePosixPath, PureWindowsPath

__all__ = ["PathProblem", "confined_file", "relative_parts"]


class PathProblem(ValueError):
    """A path that may not or cannot be opened; the message says why and the fix."""


def relative_parts(raw: str, what: str, folder: Path) -> tuple[str, ...]:
    """The parts of a relative path written in a scene file; absolute or empty paths raise."""
    if not raw.strip():
        raise PathProblem(f"the path is empty; give the {what}'s name")
    relative = PurePosixPath(raw.replace("\\", "/"))
    if relative.is_absolute() or PureWindowsPath(raw).drive:
        raise PathProblem(
            f"'{raw}' is an absolute path; {what} paths are relative to the scene file's "
            f"folder ({folder}): move the file there and give its relative path"
        )
    return relative.parts


def inside_root(candidate: Path, root: Path, raw: str, what: str) -> Path:
    """``candidate`` resolved; a PathProblem if it leads outside ``root`` (resolved)."""
    try:
        resolved = candidate.resolve()
    except (OSError, RuntimeError) as error:  # RuntimeError: a symlink loop (Python 3.11)
        raise PathProblem(f"cannot open '{raw}': {error}") from error
    if not resolved.is_relative_to(root):
        raise PathProblem(
            f"'{raw}' leads outside the scene's folder (to {resolved}); {what}s must be inside "
            f"{root}: copy the file there (or load the scene with a root folder that holds it)"
        )
    return resolved


def confined_file(raw: str, folder: Path, root: Path, what: str) -> tuple[Path, Path]:
    """(path to open, resolved path) of ``raw`` relative to ``folder``, which must name an
    existing file inside ``root`` (an already resolved folder)."""
    candidate = folder.joinpath(*relative_parts(raw, what, folder))
    resolved = inside_root(candidate, root, raw, what)
    try:
        if not resolved.exists():
            raise PathProblem(
                f"{what} '{raw}' not found (looked for {candidate}); check the name: paths are "
                "relative to the scene file's folder"
            )
        if not resolved.is_file():
            raise PathProblem(f"'{raw}' is not a file; point path at a {what}")
    except OSError as error:
        raise PathProblem(f"cannot open '{raw}': {error}") from error
    return candidate, resolved

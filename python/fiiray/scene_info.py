"""A loaded scene's statistics as plain JSON values, for `fiiray info` and the farm's API."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return dataclasses.asdict(value)
    if isinstance(value, set | frozenset):
        return sorted(value)
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def scene_info(scene: Any) -> dict[str, Any]:
    """Statistics of a loaded scene as plain JSON values (what `fiiray info --json` prints)."""
    info = dict(scene.info())
    info.setdefault("path", str(scene.path))
    if getattr(scene, "settings", None) is not None:
        info.setdefault("settings", dataclasses.asdict(scene.settings))
    info.setdefault("warnings", list(getattr(scene, "warnings", [])))
    # Round-trip through JSON so text and JSON output show the same plain values.
    return json.loads(json.dumps(info, default=_jsonable))

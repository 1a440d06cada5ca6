"""Uploaded scenes, stored content-addressed: scenes/{id}/bundle (as uploaded), files/ (unpacked),
info.json. The id is a hash of the bundle's bytes, so uploading the same bundle twice stores it
once and a worker can check what it downloaded."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

from fiiray.bundle_messages import relative_to_bundle
from fiiray.bundles import BundleError, BundleLimits, unpack_bundle
from fiiray.scene_info import scene_info

SCENE_ID_LENGTH = 32  # hex digits of the SHA-256 of the bundle


def bundle_id(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()[:SCENE_ID_LENGTH]


class SceneStore:
    def __init__(self, root: Path, limits: BundleLimits, max_triangles: int) -> None:
        self.root = root
        self.limits = limits
        self.max_triangles = max_triangles
        self.root.mkdir(parents=True, exist_ok=True)

    def _dir(self, scene_id: str) -> Path:
        if len(scene_id) != SCENE_ID_LENGTH or not all(c in "0123456789abcdef" for c in scene_id):
            raise KeyError(scene_id)
        return self.root / scene_id

    def add(self, upload: Path, filename: str) -> tuple[dict[str, Any], bool]:
        """Store an uploaded bundle; returns (scene info, whether it is new). A bundle that does
        not unpack or load raises BundleError with the loader's message."""
        scene_id = bundle_id(upload)
        existing = self.get(scene_id)
        if existing is not None:
            return existing, False
        staging = Path(tempfile.mkdtemp(prefix=".incoming-", dir=self.root))
        try:
            files = staging / "files"
            scene_file = unpack_bundle(upload, files, filename=filename, limits=self.limits)
            stats = self._validate(scene_file, files, filename)
            info = {
                "id": scene_id,
                "filename": Path(filename).name or "bundle",
                "scene_file": scene_file.relative_to(files).as_posix(),
                "size_bytes": upload.stat().st_size,
                "uploaded_at": time.time(),
                "info": stats,
            }
            shutil.copyfile(upload, staging / "bundle")
            (staging / "info.json").write_text(json.dumps(info))
            try:
                os.rename(staging, self.root / scene_id)
            except OSError:
                # Another upload of the same bundle won the race; its copy is identical.
                shutil.rmtree(staging, ignore_errors=True)
            return info, True
        finally:
            if staging.exists():
                shutil.rmtree(staging, ignore_errors=True)

    def _validate(self, scene_file: Path, files: Path, filename: str) -> dict[str, Any]:
        from fiiray.scene_loader import load_scene

        try:
            scene = load_scene(scene_file)
        except (ValueError, OSError) as e:  # SceneError is a ValueError
            # The loader names the staging folder and where paths resolved to (through
            # /proc/self/cwd, say): the sender knows only the bundle's member names.
            message = relative_to_bundle(str(e), files)
            raise BundleError(f"the scene does not load: {message}", bundle=filename) from None
        stats = scene_info(scene)
        stats.pop("path", None)
        root = files.resolve()
        stats["files"] = [Path(f).resolve().relative_to(root).as_posix() for f in stats["files"]]
        triangles = int(stats.get("triangles", 0))
        if triangles > self.max_triangles:
            raise BundleError(
                f"the scene has {triangles:,} triangles, more than this farm accepts "
                f"({self.max_triangles:,}; setting FIIRAY_MAX_TRIANGLES)",
                status=413,
                bundle=filename,
            )
        return stats

    def get(self, scene_id: str) -> dict[str, Any] | None:
        try:
            path = self._dir(scene_id) / "info.json"
        except KeyError:
            return None
        return json.loads(path.read_text()) if path.exists() else None

    def list(self) -> list[dict[str, Any]]:
        infos = [
            json.loads((d / "info.json").read_text())
            for d in self.root.iterdir()
            if not d.name.startswith(".") and (d / "info.json").exists()
        ]
        return sorted(infos, key=lambda i: i["uploaded_at"])

    def bundle_path(self, scene_id: str) -> Path | None:
        try:
            path = self._dir(scene_id) / "bundle"
        except KeyError:
            return None
        return path if path.exists() else None

    def scene_file(self, scene_id: str) -> Path | None:
        info = self.get(scene_id)
        return None if info is None else self._dir(scene_id) / "files" / info["scene_file"]

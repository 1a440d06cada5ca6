"""Scenes a worker has loaded, kept so each scene's BVH is built once per worker (thread-safe).

Bundles are downloaded from the API, checked against their content-hash id, unpacked with the
same safe unpacker the service uses, and loaded. The least recently used scenes are dropped
when the loaded scenes' memory passes the budget.
"""

from __future__ import annotations

import hashlib
import shutil
import threading
from collections import OrderedDict
from pathlib import Path
from typing import Any

from fiiray.bundles import unpack_bundle
from fiiray.scene_loader import load_scene
from fiiray.worker.api_client import ApiClient


class SceneCache:
    def __init__(self, folder: Path, api: ApiClient, memory_budget: int) -> None:
        self.folder = folder
        self.api = api
        self.memory_budget = memory_budget
        self._scenes: OrderedDict[str, tuple[Any, int]] = OrderedDict()
        self.loads = 0  # scenes loaded (BVHs built) since start
        self._lock = threading.Lock()

    def files_folder(self, scene_id: str) -> Path:
        """Where the scene's bundle is unpacked."""
        return self.folder / scene_id / "files"

    def get(self, scene_id: str) -> Any:
        # One lock for all: a worker's render slots asking for a scene being loaded wait for
        # it rather than load it twice.
        with self._lock:
            return self._get(scene_id)

    def _get(self, scene_id: str) -> Any:
        if scene_id in self._scenes:
            self._scenes.move_to_end(scene_id)
            return self._scenes[scene_id][0]
        scene = self._load(scene_id)
        size = int(scene.info().get("memory_bytes", 0))
        self._scenes[scene_id] = (scene, size)
        self.loads += 1
        while (
            len(self._scenes) > 1 and sum(s for _, s in self._scenes.values()) > self.memory_budget
        ):
            evicted, _ = self._scenes.popitem(last=False)
            shutil.rmtree(self.folder / evicted, ignore_errors=True)
        return scene

    def _load(self, scene_id: str) -> Any:
        target = self.folder / scene_id
        shutil.rmtree(target, ignore_errors=True)
        target.mkdir(parents=True)
        bundle = target / "bundle"
        self.api.download_bundle(scene_id, bundle)
        digest = hashlib.sha256(bundle.read_bytes()).hexdigest()
        if not digest.startswith(scene_id):
            raise ValueError(
                f"scene {scene_id}: the downloaded bundle's hash is {digest[: len(scene_id)]}; "
                "the download was corrupted or the service's store was changed"
            )
        scene_file = unpack_bundle(bundle, self.files_folder(scene_id))
        return load_scene(scene_file)

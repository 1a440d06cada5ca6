"""A worker's scene cache: each scene is downloaded, checked and loaded once; the least recently
used scenes go when the memory budget is exceeded; a corrupted download is refused."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest
from farm_harness import SCENES, zip_folder

from fiiray.worker.scene_cache import SceneCache


class BundleShelf:
    """Stands in for the API's bundle download: serves bundles from memory, counts requests."""

    def __init__(self) -> None:
        self.bundles: dict[str, bytes] = {}
        self.downloads = 0

    def add(self, folder: Path) -> str:
        data = zip_folder(folder)
        scene_id = hashlib.sha256(data).hexdigest()[:32]
        self.bundles[scene_id] = data
        return scene_id

    def download_bundle(self, scene_id: str, dest: Path) -> None:
        self.downloads += 1
        dest.write_bytes(self.bundles[scene_id])


def test_each_scene_is_loaded_once_and_evicted_by_memory(tmp_path):
    shelf = BundleShelf()
    a = shelf.add(SCENES / "cornell-box")
    b = shelf.add(SCENES / "cornell-box-mirror-glass")
    cache = SceneCache(tmp_path, shelf, memory_budget=1)  # room for one scene at a time
    first = cache.get(a)
    assert cache.get(a) is first and cache.loads == 1 and shelf.downloads == 1
    cache.get(b)
    assert not (tmp_path / a).exists()  # a was evicted, b is kept however large it is
    cache.get(a)
    assert cache.loads == 3
    roomy = SceneCache(tmp_path / "roomy", shelf, memory_budget=1 << 30)
    roomy.get(a), roomy.get(b), roomy.get(a)
    assert roomy.loads == 2


def test_a_corrupted_download_is_refused(tmp_path):
    shelf = BundleShelf()
    scene_id = shelf.add(SCENES / "cornell-box")
    shelf.bundles[scene_id] = shelf.bundles[scene_id][:-10] + b"x" * 10
    with pytest.raises(ValueError, match="hash"):
        SceneCache(tmp_path, shelf, memory_budget=1 << 30).get(scene_id)

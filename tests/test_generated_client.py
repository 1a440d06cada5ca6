"""A client generated from docs/openapi.json by openapi-python-client, end to end against a live
farm: upload, submit, poll, download the PNG and the EXR, and read a 422's message (which the
generated client once failed to parse: the farm's own 422s were not the documented array)."""

from __future__ import annotations

import importlib
import io
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
from farm_harness import REPO, SCENES, TOKEN, FarmHarness, zip_folder

from fiiray.imageio import read_image

PACKAGE = "fiiray_generated_client"
# openapi-python-client reads only JSON and octet-stream bodies; images are files to it.
CONFIG = """content_type_overrides:
  image/png: application/octet-stream
  image/x-exr: application/octet-stream
"""


@pytest.fixture
def client_package(tmp_path: Path) -> Iterator[ModuleType]:
    config = tmp_path / "client-config.yaml"
    config.write_text(CONFIG)
    bin_dir = Path(sys.executable).parent
    subprocess.run(
        [
            str(bin_dir / "openapi-python-client"),
            "generate",
            "--path",
            str(REPO / "docs" / "openapi.json"),
            "--meta",
            "none",
            "--output-path",
            str(tmp_path / PACKAGE),
            "--config",
            str(config),
            "--fail-on-warning",
        ],
        check=True,
        capture_output=True,
        cwd=tmp_path,
        env={"PATH": str(bin_dir)},  # its ruff post-hooks: the venv's
    )
    sys.path.insert(0, str(tmp_path))
    try:
        yield importlib.import_module(PACKAGE)
    finally:
        sys.path.remove(str(tmp_path))
        for name in [n for n in sys.modules if n.split(".")[0] == PACKAGE]:
            del sys.modules[name]


def test_a_generated_client_drives_the_farm(tmp_path, redis_url, client_package):
    api = importlib.import_module(f"{PACKAGE}.api")
    jobs = importlib.import_module(f"{PACKAGE}.api.jobs")
    models = importlib.import_module(f"{PACKAGE}.models")
    types = importlib.import_module(f"{PACKAGE}.types")
    for name in ("create_job", "get_job", "image_png", "image_exr"):
        importlib.import_module(f"{jobs.__name__}.{name}")
    upload_scene = importlib.import_module(f"{api.__name__}.scenes.upload_scene")

    farm = FarmHarness(tmp_path, redis_url)
    try:
        farm.start_service()
        farm.start_worker()
        client = client_package.AuthenticatedClient(base_url=farm.url, token=TOKEN)
        bundle = types.File(
            payload=io.BytesIO(zip_folder(SCENES / "cornell-box")), file_name="c.zip"
        )
        scene = upload_scene.sync(client=client, body=models.BodyUploadScene(file=bundle))
        assert isinstance(scene, models.SceneInfo), scene

        # A farm-level 422 (the models' checks pass, the scene does not exist) reads as the
        # document's HTTPValidationError, its message and field at hand.
        body = models.JobCreate(scene_id="f" * 32, width=16, height=16)
        refused = jobs.create_job.sync(client=client, body=body)
        assert isinstance(refused, models.HTTPValidationError), refused
        [error] = refused.detail
        assert error.loc == ["body", "scene_id"] and "no such scene" in error.msg

        body = models.JobCreate(
            scene_id=scene.id, width=16, height=12, stop=models.StopRule(spp=4), seed=3
        )
        job = jobs.create_job.sync(client=client, body=body)
        assert isinstance(job, models.JobStatus), job
        deadline = time.monotonic() + 90
        while (job := jobs.get_job.sync(job.id, client=client)).state.value != "finished":
            assert job.state.value in ("queued", "running"), job
            assert time.monotonic() < deadline, job
            time.sleep(0.2)

        png = jobs.image_png.sync(job.id, client=client)
        exr = jobs.image_exr.sync(job.id, client=client)
        assert isinstance(png, types.File) and isinstance(exr, types.File), (png, exr)
        for name, file in (("image.png", png), ("image.exr", exr)):
            (tmp_path / name).write_bytes(file.payload.read())
        linear = read_image(tmp_path / "image.exr")
        assert linear.shape[:2] == (12, 16) and float(np.mean(linear[..., :3])) > 0
        assert read_image(tmp_path / "image.png").shape[:2] == (12, 16)
    finally:
        farm.close()

"""Schemathesis against a live `fiiray serve`: every check, a fixed number of examples and seed.

The in-process tests (test_api_contract, test_service_api) check the document's parts; this one
checks that the running farm answers only what the document says (status codes, bodies, media
types, headers, Allow on 405, auth), from requests generated from the document itself."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from farm_harness import REPO, SCENES, TOKEN, served_farm

CONFIG = REPO / "tests" / "schemathesis.toml"
# Examples per operation: bounded by count, not time, so every run tries the same requests.
EXAMPLES = 5


@pytest.fixture
def farm(tmp_path, redis_url):
    with served_farm(tmp_path, redis_url) as harness:
        yield harness


def test_the_live_farm_answers_as_its_document_says(farm, tmp_path):
    scene_id = farm.upload(SCENES / "cornell-box")
    # No worker: the job stays queued, so its operations answer (404 for its image).
    job = farm.submit(scene_id, width=16, height=16, stop={"spp": 1})
    env = {**os.environ, "FIIRAY_TEST_JOB_ID": job["id"], "FIIRAY_TEST_SCENE_ID": scene_id}
    command = [
        sys.executable,
        "-m",
        "schemathesis.cli",
        "--config-file",
        str(CONFIG),
        "run",
        f"{farm.url}/openapi.json",
        "--header",
        f"Authorization: Bearer {TOKEN}",
        "--checks",
        "all",
        "--max-examples",
        str(EXAMPLES),
        "--seed",
        "1",
        "--no-color",
    ]
    # Its cache and Hypothesis's database go to the test's folder; the timeout only ends a hang.
    run = subprocess.run(
        command, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600
    )
    assert run.returncode == 0, run.stdout[-12000:] + run.stderr[-4000:]
    assert "19 selected / 19 total" in run.stdout, run.stdout[-4000:]

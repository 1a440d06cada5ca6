"""Schemathesis against a live `fiiray serve`: every check, bounded examples, under a minute.

The in-process tests (test_api_contract, test_service_api) check the document's parts; this one
checks that the running farm answers only what the document says (status codes, bodies, media
types, headers, Allow on 405, auth), from requests generated from the document itself."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest
from farm_harness import REPO, SCENES, TOKEN, FarmHarness

CONFIG = REPO / "tests" / "schemathesis.toml"
BUDGET_SECONDS = 60


@pytest.fixture
def farm(tmp_path, redis_url):
    harness = FarmHarness(tmp_path, redis_url)
    try:
        harness.start_service()
        yield harness
    finally:
        harness.close()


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
        "10",
        "--seed",
        "1",
        "--max-time",
        str(BUDGET_SECONDS - 15),  # the phases beyond fuzzing, and start-up, fit the rest
        "--no-color",
    ]
    started = time.monotonic()
    # Its cache and Hypothesis's database go to the test's folder.
    run = subprocess.run(
        command, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=BUDGET_SECONDS * 2
    )
    elapsed = time.monotonic() - started
    assert run.returncode == 0, run.stdout[-12000:] + run.stderr[-4000:]
    assert "16 selected / 16 total" in run.stdout, run.stdout[-4000:]
    assert elapsed < BUDGET_SECONDS, f"schemathesis took {elapsed:.0f} s"

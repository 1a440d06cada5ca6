"""The web viewer (web/), driven in Chromium against a real farm: `fiiray serve` with one worker
and its own Redis, started as a subprocess the way users start it."""

from __future__ import annotations

import contextlib
import os
import re
import signal
import subprocess
import sys
import time
import zipfile
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from playwright.sync_api import Browser, ConsoleMessage, Page, expect, sync_playwright

from fiiray.imageio import read_image
from fiiray.service.redis_server import free_port

REPO = Path(__file__).resolve().parents[1]
CORNELL_DIR = REPO / "scenes" / "cornell-box"
CHROMIUM = Path("/usr/bin/chromium")
TOKEN = "viewer-test-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
RENDER_TIMEOUT_MS = 120_000


def _stop(proc: subprocess.Popen[bytes]) -> None:
    """SIGINT for a clean shutdown, then SIGTERM and SIGKILL; also reaps what it left behind."""
    for sig, grace in ((signal.SIGINT, 30), (signal.SIGTERM, 10), (signal.SIGKILL, 10)):
        if proc.poll() is not None:
            break
        proc.send_signal(sig)
        try:
            proc.wait(grace)
        except subprocess.TimeoutExpired:
            continue
    # The farm's own session: its worker and Redis must not outlive the test run.
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


@contextlib.contextmanager
def _serve(root: Path, **settings: str) -> Iterator[str]:
    """Base URL of a running farm whose API token is TOKEN (settings: FIIRAY_* variables)."""
    port = free_port()
    env = {**os.environ, "FIIRAY_API_TOKEN": TOKEN, **settings}
    env.pop("FIIRAY_REDIS_URL", None)  # the farm then starts a Redis of its own
    cmd = [sys.executable, "-m", "fiiray.cli", "serve", "--host", "127.0.0.1", "--port", str(port)]
    cmd += ["--data", str(root / "data"), "--workers", "1"]
    log_path = root / "serve.log"
    with open(log_path, "wb") as log:  # a file, not a pipe: a full pipe would block the farm
        proc = subprocess.Popen(
            cmd, cwd=REPO, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
        )
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            if proc.poll() is not None:
                pytest.fail(
                    f"`fiiray serve` exited with {proc.returncode}:\n{log_path.read_text()}"
                )
            try:
                if httpx.get(f"{base}/api/v1/jobs", headers=AUTH, timeout=2).status_code == 200:
                    break
            except httpx.TransportError:
                pass
            if time.monotonic() > deadline:
                pytest.fail(f"the farm did not answer within 60 s:\n{log_path.read_text()}")
            time.sleep(0.25)
        yield base
    finally:
        _stop(proc)


@pytest.fixture(scope="module")
def farm(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """A farm with public reads, the default."""
    with _serve(tmp_path_factory.mktemp("farm")) as base:
        yield base


@pytest.fixture(scope="module")
def private_farm(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """A farm that wants the token for every read too."""
    with _serve(tmp_path_factory.mktemp("private"), FIIRAY_PUBLIC_READ="false") as base:
        yield base


@pytest.fixture(scope="module")
def scene_zip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """scenes/cornell-box zipped as a user would zip the folder."""
    path = tmp_path_factory.mktemp("scene") / "cornell-box.zip"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for f in sorted(CORNELL_DIR.iterdir()):
            z.write(f, f"cornell-box/{f.name}")
    return path


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    with sync_playwright() as pw:
        browser = pw.chromium.launch(
            executable_path=str(CHROMIUM),
            headless=True,
            args=[
                "--no-sandbox",
                "--disable-gpu",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                "--no-first-run",
            ],
        )
        yield browser
        browser.close()


@contextlib.contextmanager
def _open_viewer(browser: Browser, base: str) -> Iterator[Page]:
    """The viewer in a fresh context (no saved token); fails the test on any script error."""
    context = browser.new_context(viewport={"width": 1400, "height": 900}, accept_downloads=True)
    page = context.new_page()
    problems: list[str] = []
    page.on("pageerror", lambda err: problems.append(f"page error: {err}"))

    def on_console(msg: ConsoleMessage) -> None:
        # HTTP error responses are logged by Chromium itself; the page reports those in its banner.
        if msg.type == "error" and not msg.text.startswith("Failed to load resource"):
            problems.append(f"console error: {msg.text}")

    page.on("console", on_console)
    page.goto(base + "/")
    yield page
    context.close()
    assert not problems, "\n".join(problems)


@pytest.fixture
def viewer(browser: Browser, farm: str) -> Iterator[Page]:
    with _open_viewer(browser, farm) as page:
        yield page


@pytest.fixture
def private_viewer(browser: Browser, private_farm: str) -> Iterator[Page]:
    with _open_viewer(browser, private_farm) as page:
        yield page


def _mean(png: bytes, path: Path) -> float:
    path.write_bytes(png)
    return float(read_image(path).mean())


# The preview shows a blob: URL; data-source is the API URL the image was fetched from.
_SOURCE = "img => new URL(img.dataset.source, location.href)"


def _img_param(page: Page, name: str) -> str | None:
    return page.eval_on_selector(
        "#preview", f"(img, name) => ({_SOURCE})(img).searchParams.get(name)", name
    )


def _upload_and_select(page: Page, scene_zip: Path) -> None:
    """Give the token, upload the Cornell box and choose it for the next job."""
    page.fill("#token", TOKEN)
    page.set_input_files("#scene-file", str(scene_zip))
    page.click("#upload-button")
    option = page.locator("#scene-select option", has_text="cornell-box").first
    expect(option).to_be_attached(timeout=30_000)
    page.select_option("#scene-select", value=option.get_attribute("value"))


def test_render_through_the_viewer(
    viewer: Page, farm: str, scene_zip: Path, tmp_path: Path
) -> None:
    page = viewer
    _upload_and_select(page, scene_zip)
    # The scene summary says what lights the scene holds (the Cornell box: one area light).
    expect(page.locator("#scene-info")).to_contain_text("1 light (1 area)")

    page.fill("#name", "viewer test")
    page.fill("#width", "64")
    page.fill("#height", "64")
    page.fill("#spp", "16")
    page.select_option("#mode", "progressive")
    page.click("#submit-button")

    row = page.locator(".job-row[data-job-id]", has_text="viewer test")
    expect(row).to_have_count(1)
    job_id = row.get_attribute("data-job-id")
    page.wait_for_function(
        "() => document.querySelector('#preview').naturalWidth === 64", timeout=RENDER_TIMEOUT_MS
    )
    expect(row.locator(".job-state")).to_have_text("finished", timeout=RENDER_TIMEOUT_MS)
    expect(row.locator("progress")).to_have_attribute("value", "1")
    for button in ("#cancel-button", "#pause-button", "#resume-button"):
        expect(page.locator(button)).to_be_disabled()
    expect(page.locator("#delete-button")).to_be_enabled()

    # The preview ends on the final image, not on one from before the last merge.
    job = httpx.get(f"{farm}/api/v1/jobs/{job_id}", headers=AUTH).json()
    assert job["state"] == "finished"
    page.wait_for_function(
        f"v => ({_SOURCE})(document.querySelector('#preview')).searchParams.get('v') === v",
        arg=str(job["image_version"]),
    )
    assert _img_param(page, "exposure") == "0"
    assert _img_param(page, "gamma") is None  # the sRGB default
    src0 = page.eval_on_selector("#preview", f"img => ({_SOURCE})(img).href")
    png0 = httpx.get(src0, headers=AUTH)
    assert png0.status_code == 200 and png0.headers["content-type"].startswith("image/png")
    dark = _mean(png0.content, tmp_path / "exposure0.png")
    assert dark > 0.01, "the lit Cornell box should not be black"

    page.fill("#exposure", "2")
    expect(page.locator("#preview")).to_have_attribute(
        "data-source", re.compile(r"[?&]exposure=2(&|$)"), timeout=10_000
    )
    src2 = page.eval_on_selector("#preview", f"img => ({_SOURCE})(img).href")
    assert page.eval_on_selector("#preview", "img => img.naturalWidth") == 64
    bright = _mean(httpx.get(src2, headers=AUTH).content, tmp_path / "exposure2.png")
    assert bright > dark

    # The EXR link downloads the linear image at the job's resolution.
    exr_href = page.eval_on_selector("#download-exr", "a => a.href")
    exr = httpx.get(exr_href, headers=AUTH)
    assert exr.status_code == 200
    exr_path = tmp_path / "image.exr"
    exr_path.write_bytes(exr.content)
    assert read_image(exr_path).shape[:2] == (64, 64)
    png_href = page.eval_on_selector("#download-png", "a => a.href")
    assert re.search(r"[?&]exposure=2(&|$)", png_href)


def test_the_denoised_toggle_switches_between_raw_and_denoised(
    viewer: Page, farm: str, scene_zip: Path, tmp_path: Path
) -> None:
    page = viewer
    _upload_and_select(page, scene_zip)
    page.fill("#name", "denoise test")
    page.fill("#width", "48")
    page.fill("#height", "48")
    page.fill("#spp", "4")
    page.check("#denoise")
    page.click("#submit-button")
    row = page.locator(".job-row[data-job-id]", has_text="denoise test")
    expect(row).to_have_count(1)
    job_id = row.get_attribute("data-job-id")
    expect(row.locator(".job-state")).to_have_text("finished", timeout=RENDER_TIMEOUT_MS)
    deadline = time.monotonic() + 60
    while (job := httpx.get(f"{farm}/api/v1/jobs/{job_id}", headers=AUTH).json())[
        "denoised_version"
    ] != job["image_version"]:
        assert time.monotonic() < deadline, "the final image was not denoised within 60 s"
        time.sleep(0.25)
    page.wait_for_function(
        f"v => ({_SOURCE})(document.querySelector('#preview')).searchParams.get('v') === v",
        arg=str(job["image_version"]),
    )
    assert _img_param(page, "denoised") is None  # raw by default
    raw = httpx.get(page.eval_on_selector("#preview", f"img => ({_SOURCE})(img).href"))

    toggle = page.locator("#denoised-toggle")
    expect(toggle).to_be_enabled()
    toggle.click()
    expect(toggle).to_have_attribute("aria-pressed", "true")
    expect(page.locator("#preview")).to_have_attribute(
        "data-source", re.compile(r"[?&]denoised=true(&|$)"), timeout=10_000
    )
    assert _img_param(page, "v") == str(job["denoised_version"])
    denoised = httpx.get(page.eval_on_selector("#preview", f"img => ({_SOURCE})(img).href"))
    assert denoised.status_code == raw.status_code == 200
    assert denoised.content != raw.content
    assert "denoised=true" in page.eval_on_selector("#download-exr", "a => a.href")
    expect(page.locator("#job-stats")).to_contain_text(f"version {job['denoised_version']}")
    toggle.click()
    expect(page.locator("#preview")).not_to_have_attribute(
        "data-source", re.compile(r"denoised=true"), timeout=10_000
    )


def test_submit_without_token_shows_401(viewer: Page, farm: str, scene_zip: Path) -> None:
    page = viewer
    upload = httpx.post(
        f"{farm}/api/v1/scenes",
        headers=AUTH,
        files={"file": (scene_zip.name, scene_zip.read_bytes(), "application/zip")},
        timeout=60,
    )
    assert upload.status_code in (200, 201), upload.text
    scene_id = upload.json()["id"]
    refused = httpx.post(f"{farm}/api/v1/jobs", json={"scene_id": scene_id})
    assert refused.status_code == 401
    detail = refused.json()["detail"]
    jobs_before = len(httpx.get(f"{farm}/api/v1/jobs").json())

    page.reload()  # the scene list is read once at start-up
    expect(page.locator("#token")).to_have_value("")
    expect(page.locator(f'#scene-select option[value="{scene_id}"]')).to_be_attached()
    page.select_option("#scene-select", value=scene_id)
    page.fill("#spp", "4")
    page.click("#submit-button")

    banner = page.locator("#error-banner")
    expect(banner).to_be_visible()
    expect(banner).to_contain_text("401")
    expect(banner).to_contain_text(detail)
    assert len(httpx.get(f"{farm}/api/v1/jobs").json()) == jobs_before


def test_workers_panel_shows_the_worker(viewer: Page) -> None:
    rows = viewer.locator("#workers .worker-row")
    expect(rows).to_have_count(1, timeout=60_000)
    expect(rows.first.locator(".worker-state")).to_have_text(re.compile(r"^(idle|rendering)$"))


def test_a_private_farms_preview_and_downloads_send_the_token(
    private_viewer: Page, private_farm: str, scene_zip: Path, tmp_path: Path
) -> None:
    page = private_viewer
    upload = httpx.post(
        f"{private_farm}/api/v1/scenes",
        headers=AUTH,
        files={"file": (scene_zip.name, scene_zip.read_bytes(), "application/zip")},
        timeout=60,
    )
    assert upload.status_code in (200, 201), upload.text
    body = {"scene_id": upload.json()["id"], "name": "private", "width": 64, "height": 64}
    job = httpx.post(
        f"{private_farm}/api/v1/jobs", headers=AUTH, json={**body, "stop": {"spp": 16}}
    )
    assert job.status_code == 201, job.text
    job_id = job.json()["id"]
    assert httpx.get(f"{private_farm}/api/v1/jobs/{job_id}/image.png").status_code == 401

    page.fill("#token", TOKEN)
    page.dispatch_event("#token", "change")
    row = page.locator(f'.job-row[data-job-id="{job_id}"]')
    expect(row.locator(".job-state")).to_have_text("finished", timeout=RENDER_TIMEOUT_MS)
    row.click()
    page.wait_for_function(
        "() => document.querySelector('#preview').naturalWidth === 64", timeout=RENDER_TIMEOUT_MS
    )
    assert page.eval_on_selector("#preview", "img => img.src").startswith("blob:")

    for link, suffix in (("#download-png", "png"), ("#download-exr", "exr")):
        with page.expect_download() as download:
            page.click(link)
        assert download.value.suggested_filename == f"private.{suffix}"
        saved = tmp_path / f"image.{suffix}"
        download.value.save_as(saved)
        assert read_image(saved).shape[:2] == (64, 64)
    # The banner may still tell of the reads refused before the token was given; not of these.
    expect(page.locator("#error-banner")).not_to_contain_text("Downloading")

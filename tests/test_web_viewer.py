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
import numpy as np
import pytest
from playwright.sync_api import Browser, ConsoleMessage, Locator, Page, expect, sync_playwright

from fiiray.imageio import read_image, tone_map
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
def _open_viewer(
    browser: Browser, base: str, viewport: tuple[int, int] = (1400, 900), path: str = "/"
) -> Iterator[Page]:
    """The viewer in a fresh context (no saved token); fails the test on any script error."""
    width, height = viewport
    context = browser.new_context(
        viewport={"width": width, "height": height}, accept_downloads=True
    )
    page = context.new_page()
    problems: list[str] = []
    page.on("pageerror", lambda err: problems.append(f"page error: {err}"))

    def on_console(msg: ConsoleMessage) -> None:
        # HTTP error responses are logged by Chromium itself; the page reports those in its banner.
        if msg.type == "error" and not msg.text.startswith("Failed to load resource"):
            problems.append(f"console error: {msg.text}")

    page.on("console", on_console)
    page.goto(base + path)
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


def _upload(base: str, bundle: Path) -> str:
    upload = httpx.post(
        f"{base}/api/v1/scenes",
        headers=AUTH,
        files={"file": (bundle.name, bundle.read_bytes(), "application/zip")},
        timeout=60,
    )
    assert upload.status_code in (200, 201), upload.text
    return upload.json()["id"]


def _submit(base: str, bundle: Path, **body: object) -> str:
    """The id of a new job of the scene `bundle` (uploaded if the farm does not have it)."""
    body = {"scene_id": _upload(base, bundle), **body}
    job = httpx.post(f"{base}/api/v1/jobs", headers=AUTH, json=body)
    assert job.status_code == 201, job.text
    return job.json()["id"]


def _job(base: str, job_id: str) -> dict:
    return httpx.get(f"{base}/api/v1/jobs/{job_id}", headers=AUTH).json()


def _wait_finished(base: str, job_id: str) -> dict:
    deadline = time.monotonic() + RENDER_TIMEOUT_MS / 1000
    while (job := _job(base, job_id))["state"] != "finished":
        assert job["state"] in ("queued", "running"), job
        assert time.monotonic() < deadline, f"job {job_id} did not finish"
        time.sleep(0.2)
    return job


def _float_image(base: str, job_id: str, denoised: bool = False) -> np.ndarray:
    params = {"denoised": "true"} if denoised else {}
    r = httpx.get(f"{base}/api/v1/jobs/{job_id}/image.f32", params=params, headers=AUTH)
    assert r.status_code == 200, r.text
    shape = (int(r.headers["x-image-height"]), int(r.headers["x-image-width"]), 3)
    return np.frombuffer(r.content, "<f4").reshape(shape)


# Small frames of three shapes, rendered once for every test that only looks at images.
SHAPES = {"square": (32, 32), "portrait": (24, 48), "landscape": (48, 24)}


@pytest.fixture(scope="module")
def frames(farm: str, scene_zip: Path) -> dict[str, dict]:
    ids = {
        shape: _submit(farm, scene_zip, name=shape, width=w, height=h, stop={"spp": 4})
        for shape, (w, h) in SHAPES.items()
    }
    return {shape: _wait_finished(farm, job_id) for shape, job_id in ids.items()}


def _shown(page: Page, job: dict) -> None:
    """Wait until the preview shows `job`'s final image."""
    page.wait_for_function(
        "([id, v]) => { const c = document.querySelector('#preview');"
        " return c.dataset.job === id && c.dataset.version === v; }",
        arg=[job["id"], str(job["image_version"])],
        timeout=RENDER_TIMEOUT_MS,
    )


def _open_job(browser: Browser, base: str, job: dict, viewport=(1400, 900)):
    return _open_viewer(browser, base, viewport, f"/#{job['id']}")


_CANVAS_PIXELS = """() => { const c = document.querySelector('#preview');
  return Array.from(c.getContext('2d').getImageData(0, 0, c.width, c.height).data); }"""


def _canvas_rgb(page: Page) -> np.ndarray:
    width, height = page.eval_on_selector("#preview", "c => [c.width, c.height]")
    rgba = np.array(page.evaluate(_CANVAS_PIXELS), dtype=np.uint8).reshape(height, width, 4)
    return rgba[..., :3]


def _box(page: Page, selector: str) -> dict[str, float]:
    box = page.locator(selector).bounding_box()
    assert box is not None, selector
    return box


def _upload_and_select(page: Page, scene_zip: Path) -> None:
    """Give the token, upload the Cornell box and choose it for the next job."""
    page.fill("#token", TOKEN)
    page.set_input_files("#scene-file", str(scene_zip))
    page.click("#upload-button")
    option = page.locator("#scene-select option", has_text="cornell-box").first
    expect(option).to_be_attached(timeout=30_000)
    page.select_option("#scene-select", value=option.get_attribute("value"))


def test_render_through_the_viewer(viewer: Page, farm: str, scene_zip: Path) -> None:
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
    expect(row.locator(".job-state")).to_have_text("finished", timeout=RENDER_TIMEOUT_MS)
    expect(row.locator("progress")).to_have_attribute("value", "1")
    for button in ("#cancel-button", "#pause-button", "#resume-button"):
        expect(page.locator(button)).to_be_disabled()
    expect(page.locator("#delete-button")).to_be_enabled()
    # The preview ends on the final image, not on one from before the last merge.
    job = _job(farm, job_id)
    assert job["state"] == "finished"
    _shown(page, job)
    assert page.eval_on_selector("#preview", "c => [c.width, c.height]") == [64, 64]
    assert _canvas_rgb(page).mean() > 3, "the lit Cornell box should not be black"
    # Why it ended, and how far it got.
    expect(page.locator("#job-stats")).to_contain_text("16 spp reached")
    expect(row.locator(".job-meta")).to_contain_text("16 spp reached")
    # fiiray.fireflies' count of pixels resting on one or two samples.
    fireflies = _job(farm, job_id)["fireflies"]
    expect(page.locator("#job-stats")).to_contain_text(f"{fireflies['pixels']} firefly pixel")
    # The job list shows a thumbnail of the final image.
    thumb = row.locator("img.thumb")
    expect(thumb).to_have_attribute("src", re.compile(r"^blob:"), timeout=20_000)
    page.wait_for_function(
        "img => img.complete && img.naturalWidth === 64", arg=thumb.element_handle()
    )


def test_exposure_and_gamma_change_the_canvas_without_a_request(
    browser: Browser, farm: str, frames: dict[str, dict], tmp_path: Path
) -> None:
    job = frames["square"]
    with _open_job(browser, farm, job) as page:
        _shown(page, job)
        before = _canvas_rgb(page).astype(int)
        requests: list[str] = []
        page.on("request", lambda r: requests.append(r.url))
        page.fill("#exposure", "2")
        expect(page.locator("#exposure-value")).to_have_text("2.0")
        brighter = _canvas_rgb(page).astype(int)
        assert brighter.mean() > before.mean() + 10
        page.fill("#gamma", "3")
        expect(page.locator("#gamma-srgb")).to_have_attribute("aria-pressed", "false")
        gamma3 = _canvas_rgb(page).astype(int)
        assert not np.array_equal(gamma3, brighter)
        page.wait_for_timeout(500)  # a debounced request would have gone out by now
        # Polls of the job list and thumbnails may go out meanwhile; no image of this job at
        # other settings, nor the float image again.
        assert not [u for u in requests if "image.f32" in u or "exposure=" in u], requests
        # The browser's tone curve is the server's: its PNG at these settings, within a level.
        png_href = page.eval_on_selector("#download-png", "a => a.href")
        assert re.search(r"[?&]exposure=2(&|$)", png_href) and "gamma=3" in png_href
        png = tmp_path / "server.png"
        png.write_bytes(httpx.get(png_href, headers=AUTH).content)
        server = np.round(read_image(png)[..., :3] * 255).astype(int)
        assert np.abs(server - gamma3).max() <= 1


def _lut_display(base: str, view: str, linear: np.ndarray, exposure: float) -> np.ndarray:
    """8-bit values of the view's served LUT on `linear`, interpolated as its description says
    (log2 shaper, trilinear): what the viewer should show."""
    r = httpx.get(f"{base}/api/v1/colour/views/{view}/lut", headers=AUTH)
    assert r.status_code == 200, r.text
    n = int(r.headers["x-lut-size"])
    low, high = float(r.headers["x-lut-log2-min"]), float(r.headers["x-lut-log2-max"])
    grey = float(r.headers["x-lut-mid-grey"])
    table = np.frombuffer(r.content, "<f4").reshape(n, n, n, 3)  # [b, g, r]
    x = np.maximum(linear.astype(np.float64) * 2.0**exposure, grey * 2.0**low)
    u = np.clip((np.log2(x / grey) - low) / (high - low), 0.0, 1.0) * (n - 1)
    i = np.minimum(np.floor(u).astype(int), n - 2)
    f = u - i
    out = np.zeros(linear.shape)
    for corner in np.ndindex(2, 2, 2):  # (r, g, b) offsets
        weight = np.prod([f[..., c] if d else 1 - f[..., c] for c, d in enumerate(corner)], 0)
        r_, g_, b_ = (i[..., c] + d for c, d in enumerate(corner))
        out += weight[..., None] * table[b_, g_, r_]
    return np.round(out * 255).astype(int)


def _shows_view(page: Page, view: str) -> None:
    page.select_option("#view", view)
    page.wait_for_function(
        "v => document.querySelector('#preview').dataset.view === v", arg=f"{view}|none"
    )


def test_the_view_selector_applies_each_views_lut_fetched_once(
    browser: Browser, farm: str, frames: dict[str, dict], tmp_path: Path
) -> None:
    job = frames["square"]
    linear = _float_image(farm, job["id"])
    with _open_job(browser, farm, job) as page:
        _shown(page, job)
        standard = _canvas_rgb(page).astype(int)
        expect(page.locator("#view option")).to_have_count(3)  # the farm's list came
        requests: list[str] = []
        page.on("request", lambda r: requests.append(r.url))
        _shows_view(page, "filmic")
        filmic = _canvas_rgb(page).astype(int)
        # Every pixel as the LUT predicts: other pixels than the standard view's.
        assert np.abs(filmic - _lut_display(farm, "filmic", linear, 0.0)).max() <= 1
        assert np.abs(filmic - standard).mean() > 5
        expect(page.locator("#gamma")).to_be_disabled()
        page.fill("#exposure", "1")
        expect(page.locator("#exposure-value")).to_have_text("1.0")
        brighter = _canvas_rgb(page).astype(int)
        assert np.abs(brighter - _lut_display(farm, "filmic", linear, 1.0)).max() <= 1
        _shows_view(page, "aces")
        aces = _canvas_rgb(page).astype(int)
        assert np.abs(aces - _lut_display(farm, "aces", linear, 1.0)).max() <= 1
        _shows_view(page, "filmic")
        assert np.array_equal(_canvas_rgb(page).astype(int), brighter)
        page.wait_for_timeout(300)
        # One LUT per view, kept; no float image again, no PNG at other settings.
        luts = [u for u in requests if "/colour/views/" in u]
        assert len(luts) == 2 and "filmic/lut" in luts[0] and "aces/lut" in luts[1], luts
        assert not [u for u in requests if "image.f32" in u or "exposure=" in u], requests
        # The PNG download is the server's transform itself, which the LUT approximates.
        png_href = page.eval_on_selector("#download-png", "a => a.href")
        assert "view=filmic" in png_href and "look=none" in png_href, png_href
        png = tmp_path / "server.png"
        png.write_bytes(httpx.get(png_href, headers=AUTH).content)
        server = np.round(read_image(png)[..., :3] * 255).astype(int)
        assert np.abs(server - brighter).mean() < 0.5 and np.abs(server - brighter).max() <= 3


def test_the_probe_shows_the_float_images_values(
    browser: Browser, farm: str, frames: dict[str, dict]
) -> None:
    job = frames["landscape"]
    linear = _float_image(farm, job["id"])
    with _open_job(browser, farm, job) as page:
        _shown(page, job)
        box = _box(page, "#preview")
        height, width = linear.shape[:2]
        for x, y in ((0, 0), (width - 1, height - 1), (17, 9)):
            page.mouse.move(
                box["x"] + (x + 0.5) * box["width"] / width,
                box["y"] + (y + 0.5) * box["height"] / height,
            )
            probe = page.locator("#probe")
            expect(probe).to_have_attribute("data-x", str(x))
            text = probe.text_content() or ""
            assert text.startswith(f"x {x}, y {y}:"), text
            shown = [float(v) for v in re.findall(r"[RGB] (\S+)", text)]
            np.testing.assert_allclose(shown, linear[y, x], rtol=1e-3, atol=1e-6)


def test_zoom_one_to_one_and_fit_change_the_displayed_scale(
    browser: Browser, farm: str, frames: dict[str, dict]
) -> None:
    job = frames["square"]
    with _open_job(browser, farm, job) as page:
        _shown(page, job)
        fit = _box(page, "#preview")["width"] / 32
        stage = _box(page, "#stage")
        assert fit == pytest.approx(min(stage["width"], stage["height"]) / 32)
        page.click("#zoom-in")
        zoomed = _box(page, "#preview")
        assert zoomed["width"] / 32 == pytest.approx(2 * fit)
        expect(page.locator("#zoom-fit")).to_have_attribute("aria-pressed", "false")
        # Dragging pans.
        page.mouse.move(stage["x"] + 100, stage["y"] + 100)
        page.mouse.down()
        page.mouse.move(stage["x"] + 130, stage["y"] + 80, steps=3)
        page.mouse.up()
        panned = _box(page, "#preview")
        assert (panned["x"] - zoomed["x"], panned["y"] - zoomed["y"]) == pytest.approx((30, -20))
        page.click("#zoom-1")
        assert _box(page, "#preview")["width"] == pytest.approx(32)
        expect(page.locator("#zoom-value")).to_have_text("100 %")
        page.mouse.move(stage["x"] + stage["width"] / 2, stage["y"] + stage["height"] / 2)
        page.mouse.wheel(0, -300)  # scrolling up zooms in, twofold per 300
        expect(page.locator("#zoom-value")).to_have_text("200 %")
        page.click("#zoom-fit")
        assert _box(page, "#preview")["width"] / 32 == pytest.approx(fit)


def test_ab_comparison_shows_another_job_right_of_the_split(
    browser: Browser, farm: str, frames: dict[str, dict], scene_zip: Path
) -> None:
    a = frames["square"]
    w, h = SHAPES["square"]
    b_id = _submit(farm, scene_zip, name="square b", width=w, height=h, stop={"spp": 1})
    b = _wait_finished(farm, b_id)
    with _open_job(browser, farm, a) as page:
        _shown(page, a)
        alone = _canvas_rgb(page).astype(int)
        # Offered: jobs of the same size only (not the portrait and landscape frames).
        options = page.eval_on_selector_all("#compare option", "os => os.map(o => o.value)")
        assert b_id in options and frames["portrait"]["id"] not in options
        page.select_option("#compare", b_id)
        expect(page.locator("#compare")).to_have_attribute(
            "data-shown", f"{b_id}@{b['image_version']}"
        )
        page.fill("#split", "0.25")
        expect(page.locator("#split-line")).to_be_visible()
        split = round(0.25 * w)
        compared = _canvas_rgb(page).astype(int)
        np.testing.assert_array_equal(compared[:, :split], alone[:, :split])
        # Right of the split: B, tone-mapped as the server's PNGs are (within a level).
        b_display = tone_map(_float_image(farm, b_id)).astype(int)
        assert np.abs(compared[:, split:] - b_display[:, split:]).max() <= 1
        assert np.abs(compared[:, split:] - alone[:, split:]).max() > 10  # 1 spp against 4
        box = _box(page, "#preview")
        page.mouse.move(box["x"] + box["width"] - 1, box["y"] + 1)
        expect(page.locator("#probe")).to_contain_text(f"B x {w - 1}, y 0:")
        page.select_option("#compare", "")
        expect(page.locator("#split-line")).to_be_hidden()
        np.testing.assert_array_equal(_canvas_rgb(page), alone)


def _pause_and_settle(base: str, job_id: str) -> dict:
    """Pause the job once it has an image and wait until the chunks it had out merged: its
    image then stays as it is."""
    deadline = time.monotonic() + RENDER_TIMEOUT_MS / 1000
    while _job(base, job_id)["image_version"] < 1:
        assert time.monotonic() < deadline
        time.sleep(0.05)
    assert httpx.post(f"{base}/api/v1/jobs/{job_id}/pause", headers=AUTH).status_code == 200
    while (job := _job(base, job_id))["chunks"]["in_flight"] > 0:
        assert time.monotonic() < deadline
        time.sleep(0.1)
    return job


def test_ab_comparison_of_two_moments_of_one_job(
    browser: Browser, farm: str, scene_zip: Path
) -> None:
    # Passes of 1 spp: its image changes at every checkpoint until it ends at 4096.
    body = {"width": 32, "height": 32, "mode": "progressive", "samples_per_chunk": 1}
    job_id = _submit(farm, scene_zip, name="moments", stop={"spp": 4096}, **body)
    try:
        early = _pause_and_settle(farm, job_id)
        early_linear = _float_image(farm, job_id)
        with _open_job(browser, farm, early) as page:
            _shown(page, early)
            page.select_option("#compare", "snapshot")
            expect(page.locator("#compare")).to_have_attribute(
                "data-shown", f"snapshot@{early['image_version']}"
            )
            assert httpx.post(f"{farm}/api/v1/jobs/{job_id}/resume", headers=AUTH).is_success
            time.sleep(1)
            later = _pause_and_settle(farm, job_id)
            assert later["samples_done"] > early["samples_done"]
            _shown(page, later)
            expect(page.locator("#compare")).to_have_value("snapshot")  # B held
            compared = _canvas_rgb(page).astype(int)
            split = 16  # the slider's default: halfway
            now = tone_map(_float_image(farm, job_id)).astype(int)
            then = tone_map(early_linear).astype(int)
            assert np.abs(compared[:, :split] - now[:, :split]).max() <= 1
            assert np.abs(compared[:, split:] - then[:, split:]).max() <= 1
            assert np.abs(now - then).max() > 10
    finally:
        httpx.post(f"{farm}/api/v1/jobs/{job_id}/cancel", headers=AUTH)


# The image's bounding box within the stage and the viewport, and its corners on screen as on
# the canvas: a preview cropped by its stage (as square and portrait frames were) fails both.
@pytest.mark.parametrize("viewport", [(1024, 700), (1440, 900), (1920, 1080)])
def test_the_whole_image_is_visible(
    browser: Browser,
    farm: str,
    frames: dict[str, dict],
    viewport: tuple[int, int],
    tmp_path: Path,
) -> None:
    with _open_viewer(browser, farm, viewport) as page:
        for shape, job in frames.items():
            page.click(f'.job-row[data-job-id="{job["id"]}"]')
            _shown(page, job)
            box, stage = _box(page, "#preview"), _box(page, "#stage")
            right, bottom = box["x"] + box["width"], box["y"] + box["height"]
            assert box["x"] >= stage["x"] - 0.5 and box["y"] >= stage["y"] - 0.5, shape
            assert right <= stage["x"] + stage["width"] + 0.5, shape
            assert bottom <= stage["y"] + stage["height"] + 0.5, shape
            assert box["x"] >= 0 and box["y"] >= 0, shape
            assert right <= viewport[0] and bottom <= viewport[1], shape
            # Fitted: it fills the stage one way.
            w, h = SHAPES[shape]
            scale = min(stage["width"] / w, stage["height"] / h)
            assert box["width"] == pytest.approx(w * scale, abs=1), shape
            # The screenshot shows the canvas's corner pixels where they should be.
            shot = tmp_path / f"{shape}.png"
            page.screenshot(path=str(shot))
            screen = np.round(read_image(shot)[..., :3] * 255).astype(int)
            canvas = _canvas_rgb(page).astype(int)
            for x, y in ((0, 0), (w - 1, 0), (0, h - 1), (w - 1, h - 1)):
                sx = int(box["x"] + (x + 0.5) * box["width"] / w)
                sy = int(box["y"] + (y + 0.5) * box["height"] / h)
                assert np.abs(screen[sy, sx] - canvas[y, x]).max() <= 2, (shape, x, y)


def test_tiles_in_flight_are_drawn_and_the_worker_shows_rendering(
    viewer: Page, farm: str, scene_zip: Path
) -> None:
    # Chunks of a few seconds each, so one is in flight long enough to be seen.
    job_id = _submit(
        farm,
        scene_zip,
        name="slow tiles",
        width=64,
        height=64,
        tile_size=32,
        samples_per_chunk=4096,
        stop={"spp": 65536},
    )
    page = viewer
    try:
        page.click(f'.job-row[data-job-id="{job_id}"]')
        tile = page.locator("#tiles rect.tile.claimed")
        expect(tile.first).to_be_attached(timeout=RENDER_TIMEOUT_MS)
        expect(page.locator("#workers .worker-state").first).to_have_text("rendering")
        # What is drawn is what the service says is in flight (it changes only per chunk).
        deadline = time.monotonic() + 20
        while True:
            api_tiles = {
                (t["rect"][0], t["rect"][1], t["rect"][2] - t["rect"][0], t["worker"] is not None)
                for t in _job(farm, job_id)["tiles_in_flight"]
            }
            drawn = page.eval_on_selector_all(
                "#tiles rect",
                "rs => rs.map(r => [+r.getAttribute('x'), +r.getAttribute('y'),"
                " +r.getAttribute('width'), r.classList.contains('claimed')])",
            )
            if {tuple(d) for d in drawn} == api_tiles:
                break
            assert time.monotonic() < deadline, (drawn, api_tiles)
            time.sleep(0.3)
        assert all(t[2] == 32 for t in api_tiles) and api_tiles
    finally:
        httpx.post(f"{farm}/api/v1/jobs/{job_id}/cancel", headers=AUTH)
    expect(page.locator("#tiles rect")).to_have_count(0, timeout=20_000)
    expect(page.locator("#job-stats")).to_contain_text("cancelled at")


def test_a_folder_uploaded_twice_is_offered_once(viewer: Page, farm: str, tmp_path: Path) -> None:
    ids = []
    for stamp in ((2024, 1, 1, 0, 0, 0), (2025, 1, 1, 0, 0, 0)):
        # The same folder zipped twice: other timestamps, other bytes, another scene.
        bundle = tmp_path / "twice" / str(stamp[0]) / "twice.zip"
        bundle.parent.mkdir(parents=True)
        with zipfile.ZipFile(bundle, "w") as z:
            for f in sorted(CORNELL_DIR.iterdir()):
                z.writestr(zipfile.ZipInfo(f"twice/{f.name}", stamp), f.read_bytes())
        ids.append(_upload(farm, bundle))
    assert ids[0] != ids[1]
    viewer.reload()
    option = viewer.locator("#scene-select option", has_text="twice.zip")
    expect(option).to_have_count(1)
    expect(option).to_have_attribute("value", ids[1])  # the newest


def _shown_as(page: Page, job_id: str, version: int, denoised: bool) -> None:
    page.wait_for_function(
        "([id, v, d]) => { const c = document.querySelector('#preview');"
        " return c.dataset.job === id && c.dataset.version === v && c.dataset.denoised === d; }",
        arg=[job_id, str(version), str(denoised).lower()],
        timeout=RENDER_TIMEOUT_MS,
    )


def _submit_denoised(page: Page, scene_zip: Path, name: str, spp: int, change: str = "") -> Locator:
    """Submit a 48x48 job with Denoise (and a denoised change to stop at) through the form;
    its row in the job list."""
    _upload_and_select(page, scene_zip)
    for field, value in (("#name", name), ("#width", "48"), ("#height", "48"), ("#spp", str(spp))):
        page.fill(field, value)
    page.check("#denoise")
    page.fill("#denoised-change", change)
    page.click("#submit-button")
    return page.locator(".job-row[data-job-id]", has_text=name)


def test_the_denoised_toggle_switches_between_raw_and_denoised(
    viewer: Page, farm: str, scene_zip: Path
) -> None:
    page = viewer
    row = _submit_denoised(page, scene_zip, "denoise test", 4)
    expect(row).to_have_count(1)
    job_id = row.get_attribute("data-job-id")
    assert job_id is not None
    expect(row.locator(".job-state")).to_have_text("finished", timeout=RENDER_TIMEOUT_MS)
    deadline = time.monotonic() + 60
    while (job := _job(farm, job_id))["denoised_version"] != job["image_version"]:
        assert time.monotonic() < deadline, "the final image was not denoised within 60 s"
        time.sleep(0.25)
    _shown_as(page, job_id, job["image_version"], False)  # raw by default
    raw = _canvas_rgb(page).astype(int)
    assert "denoised" not in page.eval_on_selector("#download-exr", "a => a.href")

    toggle = page.locator("#denoised-toggle")
    expect(toggle).to_be_enabled()
    toggle.click()
    expect(toggle).to_have_attribute("aria-pressed", "true")
    _shown_as(page, job_id, job["denoised_version"], True)
    denoised = _canvas_rgb(page).astype(int)
    assert np.abs(denoised - raw).max() > 10
    # The canvas tone-maps the denoised float image (image.f32?denoised=true) itself, exposure
    # included, as the server's PNGs are (within a level).
    linear = _float_image(farm, job_id, denoised=True)
    assert np.abs(denoised - tone_map(linear).astype(int)).max() <= 1
    page.fill("#exposure", "1")
    expect(page.locator("#exposure-value")).to_have_text("1.0")
    brighter = _canvas_rgb(page).astype(int)
    assert np.abs(brighter - tone_map(linear, exposure=1.0).astype(int)).max() <= 1
    for link in ("#download-png", "#download-exr"):
        assert "denoised=true" in page.eval_on_selector(link, "a => a.href"), link
    expect(page.locator("#job-stats")).to_contain_text(f"version {job['denoised_version']}")

    toggle.click()
    _shown_as(page, job_id, job["image_version"], False)
    page.fill("#exposure", "0")
    np.testing.assert_array_equal(_canvas_rgb(page), raw)


def test_a_job_stopped_by_its_denoised_change_says_so(
    viewer: Page, farm: str, scene_zip: Path
) -> None:
    page = viewer
    row = _submit_denoised(page, scene_zip, "denoised change test", 1024, change="0.5")
    expect(row.locator(".job-state")).to_have_text("finished", timeout=RENDER_TIMEOUT_MS)
    job = _job(farm, row.get_attribute("data-job-id"))
    assert job["stop_reason"] == "denoised_change" and job["samples_done"] < 1024
    assert job["stop"]["denoised_change"] == 0.5 and job["denoised_change"] < 0.5
    expect(page.locator("#job-stats")).to_contain_text("denoised image changed")


def test_submit_without_token_shows_401(viewer: Page, farm: str, scene_zip: Path) -> None:
    page = viewer
    scene_id = _upload(farm, scene_zip)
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
    body = {"name": "private: a/b", "width": 64, "height": 64, "stop": {"spp": 16}}
    job_id = _submit(private_farm, scene_zip, **body)
    assert httpx.get(f"{private_farm}/api/v1/jobs/{job_id}/image.f32").status_code == 401

    page.fill("#token", TOKEN)
    page.dispatch_event("#token", "change")
    row = page.locator(f'.job-row[data-job-id="{job_id}"]')
    expect(row.locator(".job-state")).to_have_text("finished", timeout=RENDER_TIMEOUT_MS)
    row.click()
    _shown(page, _job(private_farm, job_id))
    expect(page.locator("#view option")).to_have_count(3)  # the views, asked again with the token

    # Both named after the job, its path characters replaced.
    for link, suffix in (("#download-png", "png"), ("#download-exr", "exr")):
        with page.expect_download() as download:
            page.click(link)
        assert download.value.suggested_filename == f"private_ a_b.{suffix}"
        saved = tmp_path / f"image.{suffix}"
        download.value.save_as(saved)
        assert read_image(saved).shape[:2] == (64, 64)
    # The banner may still tell of the reads refused before the token was given; not of these.
    expect(page.locator("#error-banner")).not_to_contain_text("Downloading")

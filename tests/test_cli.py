"""The `fiiray` command line, run as a subprocess the way users run it."""

from __future__ import annotations

import json
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from cli_runner import run_cli as fiiray

import fiiray as api
from fiiray.imageio import read_image

REPO = Path(__file__).resolve().parents[1]
CORNELL = REPO / "scenes" / "cornell-box" / "cornell-box.xml"


def _assert_clean_error(proc: subprocess.CompletedProcess[str], *fragments: str) -> None:
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("fiiray: error:"), lines[0]
    for fragment in fragments:
        assert fragment in lines[0]


def test_render_png(tmp_path: Path) -> None:
    out = tmp_path / "cornell.png"
    proc = fiiray("render", str(CORNELL), "-o", str(out), "--resolution", "16x12", "--spp", "2")
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    img = read_image(out)
    assert img.shape == (12, 16, 3)
    assert img.min() >= 0.0 and img.max() <= 1.0
    assert img.mean() > 0.01, "the lit Cornell box should not be black"
    assert "2 spp" in proc.stderr


def test_render_exr_is_linear_and_deterministic(tmp_path: Path) -> None:
    a, b = tmp_path / "a.exr", tmp_path / "b.exr"
    common = ("--resolution", "12x9", "--spp", "3", "--seed", "5", "--integrator", "simple")
    assert fiiray("render", str(CORNELL), "-o", str(a), *common).returncode == 0
    # A different thread count changes scheduling, never the result.
    assert fiiray("render", str(CORNELL), "-o", str(b), *common, "--threads", "1").returncode == 0
    img = read_image(a)
    assert img.shape == (9, 12, 3)
    assert np.all(np.isfinite(img)) and np.all(img >= 0) and img.max() > 0
    # Same samples; only the order of float additions may differ between thread counts.
    np.testing.assert_allclose(img, read_image(b), rtol=1e-5, atol=1e-7)


def test_render_time_budget(tmp_path: Path) -> None:
    out = tmp_path / "timed.exr"
    start = time.perf_counter()
    proc = fiiray("render", str(CORNELL), "-o", str(out), "--resolution", "16x12", "--time", "1")
    took = time.perf_counter() - start
    assert proc.returncode == 0, proc.stderr
    img = read_image(out)
    assert img.shape == (12, 16, 3) and img.max() > 0
    # One second of rendering plus interpreter start and scene load; generous for slow CI.
    assert took < 15.0, f"--time 1 took {took:.1f} s"


def test_render_time_budget_capped_by_spp(tmp_path: Path) -> None:
    out = tmp_path / "capped.exr"
    proc = fiiray(
        "render", str(CORNELL), "-o", str(out), "--resolution", "8x6", "--time", "60", "--spp", "3"
    )
    assert proc.returncode == 0, proc.stderr
    assert "3 spp" in proc.stderr
    assert out.is_file()


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_ctrl_c_writes_what_was_rendered(tmp_path: Path) -> None:
    out = tmp_path / "interrupted.exr"
    proc = subprocess.Popen(
        [sys.executable, "-m", "fiiray.cli", "render", str(CORNELL), "-o", str(out)]
        + ["--resolution", "32x24", "--spp", "100000000"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=REPO,
    )
    try:
        time.sleep(4.0)  # start-up, scene load and at least the one-sample first pass
        assert proc.poll() is None, proc.communicate()[1]
        sent = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        _, stderr = proc.communicate(timeout=10.0)
        took = time.perf_counter() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert "interrupted" in stderr
    assert took < 5.0, f"exit took {took:.1f} s after Ctrl-C"
    img = read_image(out)
    assert img.shape == (24, 32, 3) and img.max() > 0


def test_info_json() -> None:
    proc = fiiray("info", str(CORNELL), "--json")
    assert proc.returncode == 0, proc.stderr
    info = json.loads(proc.stdout)
    for key in ("triangles", "instances", "lights", "materials", "bounds", "features"):
        assert key in info, key
    assert isinstance(info["triangles"], int) and info["triangles"] > 0
    assert info["lights"] >= 1
    lo, hi = info["bounds"]
    assert len(lo) == 3 and all(a <= b for a, b in zip(lo, hi, strict=True))
    assert isinstance(info["features"], list)
    assert "area_lights" in info["features"]


def test_info_text() -> None:
    proc = fiiray("info", str(CORNELL))
    assert proc.returncode == 0, proc.stderr
    for label in ("triangles:", "instances:", "lights:", "materials:", "bounds:", "features:"):
        assert label in proc.stdout, proc.stdout


@pytest.mark.parametrize("command", ["render", "info"])
def test_missing_scene_is_a_one_line_error(tmp_path: Path, command: str) -> None:
    missing = tmp_path / "no-such-scene.xml"
    extra = ["-o", str(tmp_path / "x.png")] if command == "render" else []
    _assert_clean_error(fiiray(command, str(missing), *extra), "no-such-scene.xml", "not exist")


def test_malformed_scene_is_a_one_line_error(tmp_path: Path) -> None:
    bad = tmp_path / "broken.xml"
    bad.write_text("<scene><shape type='obj'", encoding="utf-8")
    _assert_clean_error(fiiray("info", str(bad)), "broken.xml")


def test_bad_output_extension_fails_before_rendering(tmp_path: Path) -> None:
    proc = fiiray("render", str(CORNELL), "-o", str(tmp_path / "out.jpg"), "--spp", "100000")
    _assert_clean_error(proc, "unsupported extension")


def test_bad_resolution_is_a_usage_error(tmp_path: Path) -> None:
    proc = fiiray("render", str(CORNELL), "-o", str(tmp_path / "a.png"), "--resolution", "big")
    assert proc.returncode == 2
    assert "WIDTHxHEIGHT" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_help_works_without_a_scene() -> None:
    proc = fiiray("render", "--help")
    assert proc.returncode == 0
    assert "--time" in proc.stdout and "--resolution" in proc.stdout


@pytest.mark.parametrize(
    ("args", "usage", "hint"),
    [
        (
            ["jobs", "show", "abc", "--jsno"],
            "usage: fiiray jobs show",
            "--jsno (did you mean --json?)",
        ),
        # A prefix of an option is not that option.
        (
            ["render", str(CORNELL), "-o", "x.png", "--sp", "4"],
            "usage: fiiray render",
            "--sp (did you mean --spp?)",
        ),
        (["submit", "x.xml", "--wiat"], "usage: fiiray submit", "--wiat (did you mean --wait?)"),
        # Not hidden by the missing -o.
        (["render", str(CORNELL), "--out", "x.png"], "usage: fiiray render", "did you mean"),
        (["keys", "list", "--bogus"], "usage: fiiray keys list", "unrecognized arguments: --bogus"),
    ],
)
def test_an_unknown_option_gets_its_commands_usage_and_the_nearest_option(
    args: list[str], usage: str, hint: str
) -> None:
    proc = fiiray(*args)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.startswith(usage) and hint in proc.stderr, proc.stderr


def test_render_writes_every_output_from_one_render(tmp_path: Path) -> None:
    png, exr = tmp_path / "a.png", tmp_path / "a.exr"
    proc = fiiray(
        "render", str(CORNELL), "-o", str(png), "-o", str(exr), "--resolution", "8x8", "--spp", "2"
    )
    assert proc.returncode == 0, proc.stderr
    assert read_image(png).shape == read_image(exr).shape == (8, 8, 3)
    # One render, both files named in its one summary line.
    assert f"wrote {png}, {exr}" in proc.stderr


def test_strategy_images(tmp_path: Path) -> None:
    folder = tmp_path / "strategies"
    args = ["render", str(CORNELL), "-o", str(tmp_path / "c.exr"), "--resolution", "8x8"]
    proc = fiiray(*args, "--spp", "1", "--integrator", "bidir", "--strategy-images", str(folder))
    assert proc.returncode == 0, proc.stderr
    # Path lengths 1 to 5: 2 + 3 + 4 + 5 + 6 strategies.
    names = sorted(p.name for p in folder.iterdir())
    assert len(names) == 20 and "s0-t2.exr" in names and "s5-t1.exr" in names
    _assert_clean_error(fiiray(*args, "--strategy-images", str(folder)), "bidir")


def test_render_pssmlt_options_reach_the_renderer(tmp_path: Path) -> None:
    # The command line's passes are pssmlt chunks of their own: equal to the same passes
    # rendered through the API, and changed by each Metropolis option.
    out = tmp_path / "mlt.exr"
    common = ("--resolution", "12x9", "--spp", "3", "--seed", "5", "--integrator", "pssmlt")
    options = ("--pssmlt-integrator", "bidir", "--pssmlt-large-step", "0.5", "--pssmlt-chains", "4")
    proc = fiiray("render", str(CORNELL), "-o", str(out), *common, *options)
    assert proc.returncode == 0, proc.stderr
    img = read_image(out)
    assert img.shape == (9, 12, 3) and np.all(np.isfinite(img)) and img.mean() > 0.01
    scene = api.load_scene(CORNELL)
    settings = {
        "width": 12,
        "height": 9,
        "seed": 5,
        "integrator": "pssmlt",
        "pssmlt_integrator": "bidir",
        "pssmlt_large_step": 0.5,
        "pssmlt_chains": 4,
    }
    # The command line's passes: 1 sample, then at most doubling (see fiiray.progressive).
    total = api.render_chunk(scene, settings, samples=(0, 1))
    total = total.accumulate(api.render_chunk(scene, settings, samples=(1, 1)))
    total = total.accumulate(api.render_chunk(scene, settings, samples=(2, 1)))
    other = fiiray("render", str(CORNELL), "-o", str(tmp_path / "b.exr"), *common)
    assert other.returncode == 0, other.stderr
    assert not np.allclose(read_image(tmp_path / "b.exr"), img)
    bad = fiiray("render", str(CORNELL), "-o", str(out), *common, "--pssmlt-large-step", "2")
    _assert_clean_error(bad, "pssmlt_large_step")
    np.testing.assert_allclose(img, total.image(), rtol=1e-4, atol=1e-6)


def test_serve_with_its_port_in_use_fails_first_and_names_the_flag(tmp_path: Path) -> None:
    data = tmp_path / "data"
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = str(taken.getsockname()[1])
        proc = fiiray("serve", "--port", port, "--data", str(data), "--workers", "0", timeout=60)
    assert proc.returncode == 1, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("fiiray: error:"), proc.stderr
    assert f"port {port}" in lines[0] and "in use" in lines[0] and "--port" in lines[0]
    # Nothing was started or printed before the check: no URL, no token, no Redis.
    assert proc.stdout == ""
    assert not (data / "redis").exists() and not (data / "api-token").exists()

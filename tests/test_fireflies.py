"""Fireflies (fiiray.fireflies): planted single-sample spikes are found exactly, a smooth
converged frame has none, a real caustic render has some at low spp and fewer at higher, and
`fiiray render` reports them on stderr and in the EXR's header."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest
from cli_runner import run_cli

import fiiray
from fiiray.fireflies import MIN_SAMPLES, find_fireflies

REPO = Path(__file__).resolve().parents[1]
CAUSTIC = REPO / "scenes" / "caustic" / "caustic.xml"


def _sums(samples: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """radiance, radiance_sq and the count of per-sample values (n, H, W, 3), as renders keep."""
    return samples.sum(axis=0), (samples**2).sum(axis=0), samples.shape[0]


def test_planted_single_sample_spikes_are_reported_exactly() -> None:
    rng = np.random.default_rng(3)
    samples = rng.uniform(0.5, 1.5, (32, 20, 30, 3))
    spikes = {(4, 7): 500.0, (25, 2): 2000.0, (11, 16): 80.0}  # (x, y): value of one sample
    for (x, y), value in spikes.items():
        samples[9, y, x] = value
    samples[:, 0, 0] = 0.0  # a dark pixel that caught one faint path: no firefly
    samples[5, 0, 0] = 0.01
    samples[3, 5, 5, 2] = 200.0  # a spike in one channel only
    report = find_fireflies(*_sums(samples))
    assert report.pixels == 4 and report.judged == 20 * 30
    found = [(f.x, f.y) for f in report.worst]
    assert found == [(25, 2), (4, 7), (5, 5), (11, 16)]  # brightest spike first
    assert all(1.0 <= f.effective_samples <= 2.0 for f in report.worst)
    assert report.worst[0].spike == pytest.approx(2000.0, rel=0.02)  # about the spike itself
    assert "4 firefly pixels of 600 judged (brightest at 25,2, 4,7" in report.summary()


def test_a_smooth_converged_frame_has_no_fireflies() -> None:
    rng = np.random.default_rng(4)
    samples = rng.gamma(4.0, 0.25, (256, 16, 16, 3))
    report = find_fireflies(*_sums(samples))
    assert (report.pixels, report.judged, report.worst) == (0, 256, ())


def test_pixels_with_few_samples_are_not_judged() -> None:
    samples = np.ones((MIN_SAMPLES - 1, 4, 4, 3))
    samples[0, 1, 1] = 1000.0
    report = find_fireflies(*_sums(samples))
    assert (report.pixels, report.judged) == (0, 0)
    # The same spike in a pixel that has enough samples is one.
    counts = np.full((4, 4), MIN_SAMPLES - 1)
    counts[1, 1] = MIN_SAMPLES
    radiance, radiance_sq, _ = _sums(samples)
    assert find_fireflies(radiance, radiance_sq, counts).pixels == 1


def test_a_caustic_render_has_fireflies_at_low_spp_and_fewer_at_higher() -> None:
    scene = fiiray.load_scene(CAUSTIC)
    counts = []
    for spp in (16, 128):
        chunk = fiiray.render_chunk(
            scene, {"width": 48, "height": 36, "spp": spp, "integrator": "path"}, seed=3
        )
        counts.append(find_fireflies(chunk.radiance, chunk.radiance_sq, spp).pixels)
    assert counts[0] > 0 and counts[1] < counts[0], counts


def test_render_command_reports_fireflies_on_stderr_and_in_the_exr(tmp_path: Path) -> None:
    out = tmp_path / "caustic.exr"
    args = ("--resolution", "48x36", "--spp", "16", "--seed", "3", "--integrator", "path", "-q")
    proc = run_cli("render", str(CAUSTIC), "-o", str(out), *args)
    assert proc.returncode == 0, proc.stderr
    line = re.search(r"fiiray: (\d+) firefly pixels of 1728 judged", proc.stderr)
    assert line is not None, proc.stderr
    chunk = fiiray.render_chunk(
        fiiray.load_scene(CAUSTIC),
        {"width": 48, "height": 36, "spp": 16, "integrator": "path"},
        seed=3,
    )
    expected = find_fireflies(chunk.radiance, chunk.radiance_sq, 16)
    assert int(line.group(1)) == expected.pixels > 0
    spec = oiio.ImageInput.open(str(out)).spec()
    assert spec.getattribute("fiiray:fireflies") == str(expected.pixels)
    assert json.loads(spec.getattribute("fiiray:firefly_report")) == expected.as_dict()

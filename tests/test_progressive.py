"""fiiray.progressive: pass planning, and that passes add up to a single render."""

from __future__ import annotations

import threading
import time

import numpy as np

from fiiray import _native  # noqa: E402
from fiiray.progressive import MAX_PASS_SECONDS, plan_next_pass, render_progressive  # noqa: E402
from fiiray.render import render_chunk, resolve_settings  # noqa: E402


def test_first_pass_is_one_sample() -> None:
    assert plan_next_pass(0, None, 100, None) == 1
    assert plan_next_pass(0, None, None, 5.0) == 1


def test_passes_double_up_to_the_spp_target() -> None:
    done, counts = 0, []
    while count := plan_next_pass(done, 1e-6, 100, None):
        counts.append(count)
        done += count
    assert counts == [1, 1, 2, 4, 8, 16, 32, 36]
    assert sum(counts) == 100


def test_pass_length_is_capped() -> None:
    # At 0.1 s per sample a pass may not exceed MAX_PASS_SECONDS.
    assert plan_next_pass(1000, 0.1, None, None) == round(MAX_PASS_SECONDS / 0.1)


def test_time_budget_limits_the_next_pass() -> None:
    assert plan_next_pass(8, 0.01, None, 0.05) == 4  # 0.05 s * 0.9 / 0.01 s
    assert plan_next_pass(8, 0.01, None, 0.005) == 0  # not even one sample fits: stop
    assert plan_next_pass(8, 0.01, 8, 100.0) == 0  # spp target reached


def _scene() -> object:
    b = _native.SceneBuilder()
    p = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    quad = b.add_mesh(p, np.array([[0, 1, 2], [0, 2, 3]], np.uint32))
    b.add_instance(quad, np.eye(4), b.add_material("diffuse", {}))
    b.set_camera("pinhole", {"pos": (0, -2, 2), "lookAt": (0, 0, 0), "up": (0, 0, 1)})
    b.set_environment((1.0, 0.9, 0.8))
    return b.build(threads=1)


def test_passes_add_up_to_one_render() -> None:
    scene = _scene()
    settings = resolve_settings(scene, {"width": 12, "height": 8, "spp": 11})
    progress: list[float] = []
    result = render_progressive(
        scene, settings, spp=11, seed=4, on_progress=lambda s, _t: progress.append(s)
    )
    assert result.buffers is not None and not result.cancelled
    assert result.buffers.samples == (0, 11)
    assert result.passes > 1
    whole = render_chunk(scene, settings, samples=(0, 11), seed=4)
    np.testing.assert_allclose(result.buffers.radiance, whole.radiance, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(result.buffers.weight, whole.weight, rtol=1e-9, atol=1e-12)
    assert progress[-1] == 11.0
    assert all(b >= a for a, b in zip(progress[:-1], progress[1:], strict=True))


def test_time_budget_is_respected() -> None:
    scene = _scene()
    settings = resolve_settings(scene, {"width": 64, "height": 64})
    result = render_progressive(scene, settings, spp=None, time_budget=1.0)
    assert result.buffers is not None and not result.cancelled
    # Budget plus the grace period a late pass may use before it is dropped.
    assert result.elapsed < 1.0 + 0.1 * 1.0 + 0.25 + 0.2
    assert result.buffers.samples[1] > 1


def test_cancel_keeps_finished_passes() -> None:
    scene = _scene()
    settings = resolve_settings(scene, {"width": 64, "height": 64})
    token = _native.CancelToken()
    timer = threading.Timer(1.0, token.cancel)
    timer.start()
    start = time.perf_counter()
    result = render_progressive(scene, settings, spp=10**9, cancel=token)
    timer.cancel()
    assert result.cancelled
    assert time.perf_counter() - start < 2.5
    assert result.buffers is not None and result.buffers.samples[0] == 0
    assert np.all(result.buffers.weight > 0)

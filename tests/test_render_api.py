"""fiiray.render: settings merging, rect/samples validation, cancellation and progress."""

from __future__ import annotations

import dataclasses
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from fiiray import _native  # noqa: E402
from fiiray.render import ChunkBuffers, render, render_chunk  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
CORNELL = REPO / "scenes" / "cornell-box" / "cornell-box.xml"

W, H = 8, 6


def _quad(z: float, size: float, flip: bool) -> tuple[np.ndarray, np.ndarray]:
    s = size / 2
    positions = np.array([[-s, -s, z], [s, -s, z], [s, s, z], [-s, s, z]], np.float32)
    indices = np.array([[0, 1, 2], [0, 2, 3]], np.uint32)
    # Counter-clockwise seen from +z gives a +z normal; flip to face -z.
    return positions, indices[:, ::-1].copy() if flip else indices


@pytest.fixture(scope="module")
def scene() -> object:
    """A floor at z=0 lit by a small emitter at z=2 facing down, seen from above."""
    b = _native.SceneBuilder()
    floor = b.add_mesh(*_quad(0.0, 4.0, flip=False))
    light = b.add_mesh(*_quad(2.0, 0.5, flip=True))
    diffuse = b.add_material("diffuse", {"color": (0.7, 0.7, 0.7)})
    emitter = b.add_material("emitter", {"radiance": (10.0, 10.0, 10.0)})
    identity = np.eye(4)
    b.add_instance(floor, identity, diffuse)
    b.add_instance(light, identity, emitter)
    b.set_camera("pinhole", {"pos": (0.0, -3.0, 3.0), "lookAt": (0.0, 0.0, 0.0), "up": (0, 0, 1)})
    b.set_environment((0.05, 0.05, 0.05))
    return b.build(threads=1)


def _settings(**extra: object) -> dict[str, object]:
    return {"width": W, "height": H, "spp": 2, "max_depth": 3, **extra}


def test_whole_frame_by_default(scene: object) -> None:
    buf = render_chunk(scene, _settings(), threads=1)
    assert isinstance(buf, ChunkBuffers)
    assert buf.rect == (0, 0, W, H)
    assert buf.samples == (0, 2)
    assert buf.radiance.shape == (H, W, 3) and buf.radiance.dtype == np.float64
    assert buf.radiance_sq.shape == (H, W, 3)
    assert buf.weight.shape == (H, W)
    assert np.all(buf.weight > 0)
    img = buf.image()
    assert img.dtype == np.float32 and np.all(np.isfinite(img)) and img.max() > 0


def test_rect_and_sample_range_shape_the_result(scene: object) -> None:
    buf = render_chunk(scene, _settings(), rect=(2, 1, 7, 4), samples=(3, 5), threads=1)
    assert buf.rect == (2, 1, 7, 4)
    assert buf.samples == (3, 5)
    assert buf.radiance.shape == (3, 5, 3)


@pytest.mark.parametrize(
    "rect",
    [
        (0, 0, W + 1, H),  # past the right edge
        (0, 0, W, H + 1),  # past the bottom edge
        (-1, 0, 2, 2),  # negative
        (3, 0, 3, H),  # empty in x
        (0, 4, W, 2),  # inverted in y
        (0, 0, 2),  # too short
        (0, 0, 2.5, 2),  # not integers
        "0,0,2,2",
    ],
)
def test_bad_rect_is_a_clear_value_error(scene: object, rect: object) -> None:
    with pytest.raises(ValueError, match="rect"):
        render_chunk(scene, _settings(), rect=rect)  # type: ignore[arg-type]


@pytest.mark.parametrize("samples", [(0, 0), (-1, 4), (0,), (0, 2.0), (1, 2, 3), 5])
def test_bad_samples_is_a_clear_value_error(scene: object, samples: object) -> None:
    with pytest.raises(ValueError, match="samples"):
        render_chunk(scene, _settings(), samples=samples)  # type: ignore[arg-type]


def test_unknown_setting_is_a_clear_value_error(scene: object) -> None:
    with pytest.raises(ValueError, match="unknown render setting.*widht"):
        render_chunk(scene, {"widht": 4, "width": 4, "height": 4})


def test_native_scene_needs_a_resolution(scene: object) -> None:
    with pytest.raises(ValueError, match="width and height"):
        render_chunk(scene, {"spp": 1})


def test_invalid_native_setting_is_a_value_error(scene: object) -> None:
    with pytest.raises(ValueError, match="integrator"):
        render_chunk(scene, _settings(integrator="bidirectional"), threads=1)


def test_sampling_is_deterministic_and_seeded(scene: object) -> None:
    a = render_chunk(scene, _settings(), seed=7, threads=1)
    b = render_chunk(scene, _settings(), seed=7, threads=2)
    c = render_chunk(scene, _settings(), seed=8, threads=1)
    np.testing.assert_array_equal(a.radiance, b.radiance)
    assert not np.array_equal(a.radiance, c.radiance)
    # The seed may come from the settings as well as from the argument.
    d = render_chunk(scene, _settings(seed=7), threads=1)
    np.testing.assert_array_equal(a.radiance, d.radiance)


def test_sample_ranges_add_up(scene: object) -> None:
    whole = render_chunk(scene, _settings(), samples=(0, 6), seed=3)
    parts = render_chunk(scene, _settings(), samples=(0, 2), seed=3).accumulate(
        render_chunk(scene, _settings(), samples=(2, 4), seed=3)
    )
    assert parts.samples == (0, 6)
    np.testing.assert_allclose(parts.radiance, whole.radiance, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(parts.weight, whole.weight, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(parts.radiance_sq, whole.radiance_sq, rtol=1e-9, atol=1e-12)


def test_rect_matches_the_same_pixels_of_the_frame(scene: object) -> None:
    # Tiles of a distributed render must stitch into the full-frame result.
    whole = render_chunk(scene, _settings(), seed=5)
    tile = render_chunk(scene, _settings(), rect=(2, 1, 6, 5), seed=5)
    np.testing.assert_allclose(tile.radiance, whole.radiance[1:5, 2:6], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(tile.weight, whole.weight[1:5, 2:6], rtol=1e-9, atol=1e-12)


def test_overrides_change_only_this_call(scene: object) -> None:
    wide = render_chunk(scene, _settings(width=12, height=4), samples=(0, 1))
    assert wide.radiance.shape == (4, 12, 3)
    simple = render_chunk(scene, _settings(integrator="simple", filter="box"), samples=(0, 1))
    assert simple.radiance.shape == (H, W, 3)


def test_accumulate_refuses_mismatched_buffers(scene: object) -> None:
    a = render_chunk(scene, _settings(), samples=(0, 1))
    with pytest.raises(ValueError, match="next range must start at sample 1"):
        a.accumulate(render_chunk(scene, _settings(), samples=(2, 1)))
    with pytest.raises(ValueError, match="rect"):
        a.accumulate(render_chunk(scene, _settings(), rect=(0, 0, 2, 2), samples=(1, 1)))


def test_render_returns_linear_float32_image(scene: object) -> None:
    img = render(scene, spp=2, width=W, height=H)
    assert img.shape == (H, W, 3) and img.dtype == np.float32
    assert np.all(np.isfinite(img)) and np.all(img >= 0) and img.max() > 0


@pytest.mark.parametrize("integrator", ["path", "pssmlt"])
def test_cancel_stops_quickly(scene: object, integrator: str) -> None:
    token = _native.CancelToken()
    outcome: dict[str, object] = {}
    settings = {"width": 64, "height": 64, "integrator": integrator}

    def run() -> None:
        try:
            render_chunk(scene, settings, samples=(0, 1_000_000), cancel=token)
            outcome["result"] = "finished"
        except BaseException as e:  # examined by the test thread
            outcome["error"] = e

    worker = threading.Thread(target=run)
    worker.start()
    time.sleep(0.3)
    assert worker.is_alive(), "a million samples should not be done in 0.3 s"
    cancelled_at = time.perf_counter()
    token.cancel()
    worker.join(timeout=5.0)
    stopped_after = time.perf_counter() - cancelled_at
    assert not worker.is_alive()
    assert stopped_after < 1.0, f"render stopped {stopped_after:.2f} s after cancel"
    assert token.cancelled
    assert isinstance(outcome.get("error"), _native.RenderCancelled)
    assert isinstance(outcome["error"], RuntimeError)


def test_cancelled_token_stops_before_work(scene: object) -> None:
    token = _native.CancelToken()
    token.cancel()
    start = time.perf_counter()
    with pytest.raises(_native.RenderCancelled):
        render_chunk(scene, {"width": 64, "height": 64}, samples=(0, 100_000), cancel=token)
    assert time.perf_counter() - start < 1.0


def test_progress_returning_false_cancels(scene: object) -> None:
    calls: list[float] = []

    def progress(fraction: float) -> bool:
        calls.append(fraction)
        return len(calls) < 3

    start = time.perf_counter()
    with pytest.raises(_native.RenderCancelled):
        render_chunk(scene, {"width": 64, "height": 64}, samples=(0, 1_000_000), progress=progress)
    assert time.perf_counter() - start < 5.0
    assert len(calls) == 3


def _spp_for_seconds(scene: object, seconds: float) -> int:
    """Samples per pixel that take about `seconds` at 64x48, measured rather than guessed."""
    start = time.perf_counter()
    render_chunk(scene, {"width": 64, "height": 48}, samples=(0, 16))
    per_sample = (time.perf_counter() - start) / 16
    return max(16, round(seconds / max(per_sample, 1e-6)))


def test_progress_reports_increasing_fractions(scene: object) -> None:
    calls: list[tuple[float, int]] = []

    def progress(fraction: float) -> None:
        calls.append((fraction, threading.get_ident()))

    spp = _spp_for_seconds(scene, 1.0)  # several ~100 ms progress ticks
    buf = render_chunk(scene, {"width": 64, "height": 48}, samples=(0, spp), progress=progress)
    assert buf.samples == (0, spp)
    fractions = [f for f, _ in calls]
    assert len(fractions) >= 2, f"progress called {len(fractions)} times"
    assert all(0.0 <= f <= 1.0 for f in fractions), fractions
    assert all(b >= a for a, b in zip(fractions[:-1], fractions[1:], strict=True)), fractions
    assert fractions[-1] > fractions[0]
    # The contract: called from the calling thread (so callbacks need no locking).
    assert {tid for _, tid in calls} == {threading.get_ident()}


def test_loaded_scene_settings_are_overridden_not_mutated() -> None:
    from fiiray.scene_loader import load_scene

    loaded = load_scene(CORNELL)
    before = dataclasses.replace(loaded.settings)
    buf = render_chunk(loaded, {"width": 10, "height": 7}, samples=(0, 1))
    assert buf.radiance.shape == (7, 10, 3)
    assert buf.rect == (0, 0, 10, 7)
    assert loaded.settings == before
    img = render(loaded, spp=1, width=10, height=7)
    assert img.shape == (7, 10, 3) and img.max() > 0

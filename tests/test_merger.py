"""Merging chunk buffers into a job's frame: equals one render, counts each chunk once, survives
a checkpoint round trip, and estimates its error correctly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import fiiray
from fiiray import farm_protocol as fp
from fiiray.service.chunk_plan import ChunkPlan
from fiiray.service.merger import JobImage
from fiiray.settings import SPLATTING_INTEGRATORS

CORNELL = Path(__file__).resolve().parents[1] / "scenes" / "cornell-box" / "cornell-box.xml"


@pytest.fixture(scope="module")
def scene() -> fiiray.Scene:
    return fiiray.load_scene(CORNELL)


def merge_plan(scene, settings: dict, plan: ChunkPlan, splatting: bool) -> JobImage:
    image = JobImage(plan.width, plan.height, splatting)
    chunks = [
        (f"c.{r}.{g}", rect, plan.samples_of_round(r))
        for r in range(plan.rounds)
        for g, rect in enumerate(plan.regions)
    ]
    for chunk_id, rect, samples in reversed(chunks):  # any order gives the same frame
        b = fiiray.render_chunk(scene, settings, rect=rect, samples=samples, threads=1)
        # Through the wire format, as from a worker.
        assert image.add(chunk_id, fp.decode_buffers(fp.encode_buffers(b)))
    return image


@pytest.mark.parametrize("integrator", ["path", "light", "bidir"])
@pytest.mark.parametrize("mode", ["tiles", "progressive"])
def test_merged_chunks_equal_one_render(scene, integrator, mode):
    settings = {"width": 24, "height": 16, "spp": 8, "integrator": integrator, "seed": 3}
    plan = ChunkPlan(24, 16, mode, tile_size=10, samples_per_chunk=3, spp_cap=8)
    image = merge_plan(scene, settings, plan, splatting=integrator in SPLATTING_INTEGRATORS)
    reference = fiiray.render_chunk(scene, settings, threads=1).image()
    assert image.mean_samples == 8
    np.testing.assert_allclose(image.image(), reference, rtol=1e-5, atol=1e-6)
    assert float(reference.mean()) > 0.01


def test_metropolis_passes_merge_with_their_brightness(scene, tmp_path):
    # Each pass runs chains of its own, so the frame is the plan's passes added up (splats and
    # brightness sums alike), whatever order they arrive in, and survives a checkpoint.
    settings = {"width": 24, "height": 16, "spp": 8, "integrator": "pssmlt", "seed": 3}
    plan = ChunkPlan(24, 16, "progressive", tile_size=10, samples_per_chunk=3, spp_cap=8)
    image = merge_plan(scene, settings, plan, splatting=True)
    passes = [
        fiiray.render_chunk(scene, settings, samples=plan.samples_of_round(r), threads=1)
        for r in range(plan.rounds)
    ]
    total = passes[0]
    for p in passes[1:]:
        total = total.accumulate(p)
    np.testing.assert_allclose(image.image(), total.image(), rtol=1e-5, atol=1e-6)
    assert image.brightness == pytest.approx(total.brightness)
    image.save(tmp_path / "checkpoint.npz")
    loaded = JobImage.load(tmp_path / "checkpoint.npz")
    assert loaded.brightness == image.brightness
    np.testing.assert_array_equal(loaded.image(), image.image())


def test_a_chunk_counts_once_and_checkpoints_round_trip(scene, tmp_path):
    settings = {"width": 8, "height": 8, "spp": 4}
    b = fiiray.render_chunk(scene, settings, rect=(0, 0, 8, 4), samples=(0, 4), threads=1)
    image = JobImage(8, 8, splatting=False)
    assert image.add("a", b) is True
    assert image.add("a", b) is False
    assert image.pixel_samples == 8 * 4 * 4
    path = tmp_path / "checkpoint.npz"
    image.save(path)
    loaded = JobImage.load(path)
    assert loaded.merged == {"a"} and loaded.pixel_samples == image.pixel_samples
    np.testing.assert_array_equal(loaded.image(), image.image())
    assert loaded.add("a", b) is False
    with pytest.raises(ValueError, match="outside the frame"):
        image.add("big", fiiray.render_chunk(scene, {"width": 16, "height": 16, "spp": 1}))


def test_relative_error_matches_the_spread_of_independent_renders(scene):
    settings = {"width": 16, "height": 16, "spp": 16, "sampler": "independent"}
    estimates, images = [], []
    for seed in range(24):
        b = fiiray.render_chunk(scene, {**settings, "seed": seed}, threads=1)
        image = JobImage(16, 16, splatting=False)
        image.add("c", b)
        estimates.append(image.relative_error())
        images.append(image.image().astype(np.float64))
    stack = np.stack(images)
    empirical = np.sqrt(np.mean(stack.var(axis=0, ddof=1))) / np.mean(np.abs(stack.mean(axis=0)))
    predicted = float(np.mean(estimates))
    # 24 renders estimate the spread to about +-15%; a wrong normalisation (a missing 1/n, or
    # the sample instead of the mean's variance) is off by a factor of 4 or more.
    assert predicted == pytest.approx(empirical, rel=0.25)


def test_no_error_estimate_for_splats_or_single_samples(scene):
    image = JobImage(8, 8, splatting=True)
    assert image.relative_error() is None
    single = JobImage(8, 8, splatting=False)
    single.add("c", fiiray.render_chunk(scene, {"width": 8, "height": 8, "spp": 1}))
    assert single.relative_error() is None


def test_aovs_merge_like_radiance_and_survive_a_checkpoint(scene, tmp_path):
    settings = {"width": 24, "height": 16, "spp": 8, "seed": 3, "aovs": ["albedo", "depth"]}
    plan = ChunkPlan(24, 16, "tiles", tile_size=10, samples_per_chunk=3, spp_cap=8)
    image = JobImage(24, 16, splatting=False, aovs=("albedo", "depth"))
    for r in range(plan.rounds):
        for g, rect in enumerate(plan.regions):
            b = fiiray.render_chunk(scene, settings, rect=rect, samples=plan.samples_of_round(r))
            assert image.add(f"c.{r}.{g}", fp.decode_buffers(fp.encode_buffers(b)))
    whole = fiiray.render_chunk(scene, settings, threads=1)
    for name in ("albedo", "depth"):
        np.testing.assert_allclose(image.aovs[name], whole.aovs[name], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(image.aov_image(name), whole.aov_image(name), rtol=1e-6)
    assert float(image.aov_image("depth").max()) > 0
    image.save(tmp_path / "checkpoint.npz")
    loaded = JobImage.load(tmp_path / "checkpoint.npz")
    assert list(loaded.aovs) == ["albedo", "depth"]
    np.testing.assert_array_equal(loaded.aovs["albedo"], image.aovs["albedo"])
    # A chunk without the job's AOVs (or with others) is refused, not half-merged.
    plain = fiiray.render_chunk(scene, {"width": 24, "height": 16, "spp": 1}, rect=(0, 0, 4, 4))
    with pytest.raises(ValueError, match=r"AOVs \[\] are not the job's \['albedo', 'depth'\]"):
        loaded.add("plain", plain)
    assert "plain" not in loaded.merged

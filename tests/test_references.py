"""fiiRay agrees with committed Mitsuba 3 references of the two Cornell boxes.

The references (tests/references/, made by ``python -m tests.references.make_references``) are
Mitsuba renders at 65536 spp with the variance of each pixel's mean stored beside them; this
test needs neither Mitsuba nor the bench package. fiiRay renders the same frame with the same
filter (box), sampler (independent) and max_depth, with a fixed seed (deterministic).

Statistic: z = (fiiRay - reference) / sqrt(var_fiiray + var_reference) per channel of each
4x4-pixel block, fiiRay's variance of the mean from its radiance_sq sums and the reference's
from its file (the reference is a Monte Carlo estimate too; leaving its noise out would blame
fiiRay for it). If both estimate the same image, z^2 follows chi^2(1): mean 1, median 0.455.

Why blocks and, for the mirror-glass box, the median: light reaching the walls through the glass
sphere (diffuse -> glass -> light, found only by BSDF sampling a small light through a delta
BSDF) arrives as rare, large samples. At 1024 spp most pixels have not seen one yet, so their
own variance estimate is too small and per-pixel z^2 averages ~6 even though the image mean
agrees to 0.2% (a fresh 4096-spp Mitsuba render against the Mitsuba reference gives 2.5 the
same way). Blocks pool 16 pixels' samples, and the median ignores the few blocks a firefly dominates
while a bias shared by many blocks still moves it (a bias of one standard error per block
gives a median near 1.4; the median of 192 chi^2(1) values has a spread of about 0.08).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import fiiray
from fiiray import _native

ROOT = Path(__file__).resolve().parents[1]
REFERENCES = ROOT / "tests/references"
SPP = 1024
BLOCK = 4
# Float32 storage: noise-free pixels (the light seen directly) still differ by an ulp or two.
ROUNDING_FLOOR = 1e-6


def _meta() -> dict:
    return json.loads((REFERENCES / "references.json").read_text(encoding="utf-8"))


def _blocks(a: np.ndarray) -> np.ndarray:
    k = a.shape[0] // BLOCK
    return a.reshape(k, BLOCK, k, BLOCK, a.shape[2]).sum(axis=(1, 3))


@pytest.mark.parametrize(
    ("name", "heavy_tailed"),
    [("cornell-box", False), ("cornell-box-mirror-glass", True)],
)
def test_fiiray_matches_mitsuba_reference(name: str, heavy_tailed: bool) -> None:
    meta = _meta()
    info = meta["scenes"][name]
    reference = fiiray.read_image(REFERENCES / f"{name}.exr").astype(np.float64)
    reference_var = fiiray.read_image(REFERENCES / f"{name}-variance.exr").astype(np.float64)
    size = meta["size"]
    assert reference.shape == (size, size, 3)
    assert size % BLOCK == 0

    scene = fiiray.load_scene(ROOT / info["scene"])
    settings = {
        "width": size,
        "height": size,
        "filter": "box",
        "sampler": "independent",
        "max_depth": info["max_depth"],
    }
    out = _native.render_chunk(scene.native, settings, (0, 0, size, size), (0, SPP), seed=7)
    n = np.asarray(out["weight"], dtype=np.float64)[..., None]  # box filter: the sample count
    mean = np.asarray(out["radiance"], dtype=np.float64) / n
    var = np.maximum(np.asarray(out["radiance_sq"]) / n - mean**2, 0.0) / n

    # Block means and the variances of those means (pixels are independent).
    pixels = BLOCK * BLOCK
    block_diff = _blocks(mean - reference) / pixels
    block_var = _blocks(var + reference_var + (ROUNDING_FLOOR * reference) ** 2) / pixels**2
    lit = block_var > 0  # blocks black in both must be equal exactly
    np.testing.assert_array_equal(block_diff[~lit], 0.0)
    z2 = block_diff[lit] ** 2 / block_var[lit]
    assert np.median(z2) < 1.0, f"{name}: median block z^2 = {np.median(z2):.3f} (0.455 expected)"
    if not heavy_tailed:
        assert z2.mean() < 1.5, f"{name}: mean block z^2 = {z2.mean():.3f} (1 expected)"

    # The image mean's standard error here is about 0.3% (mostly the light's edge pixels, 18 or
    # 0 by coverage), so 1% is about 3 standard errors.
    np.testing.assert_allclose(mean.mean(axis=(0, 1)), reference.mean(axis=(0, 1)), rtol=0.01)

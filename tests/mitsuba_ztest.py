"""Mitsuba 3's render test (its ``src/render/tests/test_renders.py``) for fiiRay renders: the
per-pixel z-test against a converged reference and its per-sample variance, in CIE XYZ.

The shared data (``../shared/mitsuba-tests`` next to the repository, see its README) holds the
references as linear sRGB written from XYZ with the linear 3x3 matrix, so the image, the
reference and the variance are all taken back to XYZ with the inverse (sRGB -> XYZ) matrix
before testing.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.stats import norm

from fiiray.imageio import read_image

__all__ = [
    "SAMPLE_BUDGET",
    "ZTest",
    "mitsuba_tests_folder",
    "reference_paths",
    "z_test",
]

SAMPLE_BUDGET = 2_000_000
SIGNIFICANCE = 0.01
PASS_FRACTION = 0.9975
# Linear sRGB (Rec. 709, D65) -> CIE XYZ.
SRGB_TO_XYZ = np.array(
    [
        [0.412453, 0.357580, 0.180423],
        [0.212671, 0.715160, 0.072169],
        [0.019334, 0.119193, 0.950227],
    ]
)


def mitsuba_tests_folder() -> Path:
    """``shared/mitsuba-tests`` beside the repository, or beside one of the folders holding it
    (a checkout kept one level deeper still finds it); the place beside the repository when
    there is none, so the tests' message names where it is expected."""
    repository = Path(__file__).resolve().parents[1]
    for folder in repository.parents:
        candidate = folder / "shared" / "mitsuba-tests"
        if candidate.is_dir():
            return candidate
    return repository.parent / "shared" / "mitsuba-tests"


def reference_paths(scene_file: Path) -> tuple[Path, Path]:
    """(reference, variance) EXR of ``tests/scenes/<dir>/<stem>_<integrator>.xml``."""
    stem = scene_file.stem.rsplit("_", 1)[0]
    refs = scene_file.parent / "refs"
    return refs / f"{stem}_ref_rgb.exr", refs / f"{stem}_ref_rgb_var.exr"


@dataclass
class ZTest:
    passed: bool
    pass_fraction: float
    alpha: float
    spp: int

    def __str__(self) -> str:
        verdict = "passes" if self.passed else "FAILS"
        return f"{verdict}: {100 * self.pass_fraction:.2f}% of pixel channels (spp {self.spp})"


def _xyz(image: np.ndarray) -> np.ndarray:
    return np.asarray(image, dtype=np.float64)[..., :3] @ SRGB_TO_XYZ.T


def z_test(image: np.ndarray, reference: Path, variance: Path, spp: int) -> ZTest:
    ref = _xyz(read_image(reference))
    var = _xyz(read_image(variance))
    img = _xyz(image)
    if img.shape != ref.shape:
        raise AssertionError(f"the image is {img.shape}, the reference {ref.shape}")
    z = np.abs(img - ref) * np.sqrt(spp / np.maximum(var, 1e-4))
    p = 2.0 * (1.0 - norm.cdf(z))
    pixels = ref.shape[0] * ref.shape[1]
    alpha = 1.0 - (1.0 - SIGNIFICANCE) ** (1.0 / pixels)
    fraction = float(np.mean(p > alpha))
    return ZTest(fraction >= PASS_FRACTION, fraction, alpha, spp)

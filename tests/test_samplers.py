"""Samplers: numbers depend only on (seed, pixel, index, dimension); Sobol pairs are stratified."""

import numpy as np
import pytest
from scipy import stats

from fiiray import _native


@pytest.mark.parametrize("name", ["sobol", "independent"])
def test_numbers_depend_only_on_seed_pixel_index_dimension(name: str) -> None:
    whole = _native.sample_sequence(name, 3, 5, 7, 0, 64, 6)
    parts = np.concatenate(
        [_native.sample_sequence(name, 3, 5, 7, first, n, 6) for first, n in [(0, 10), (10, 54)]]
    )
    np.testing.assert_array_equal(whole, parts)
    assert not np.array_equal(whole, _native.sample_sequence(name, 4, 5, 7, 0, 64, 6))
    assert not np.array_equal(whole, _native.sample_sequence(name, 3, 6, 7, 0, 64, 6))
    assert ((whole >= 0) & (whole < 1)).all()


@pytest.mark.parametrize("name", ["sobol", "independent"])
def test_numbers_are_uniform(name: str) -> None:
    values = np.concatenate(
        [_native.sample_sequence(name, 1, px, 0, 0, 256, 8).ravel() for px in range(64)]
    )
    assert stats.kstest(values, "uniform").pvalue > 0.001


def test_sobol_pairs_are_stratified_in_every_elementary_interval() -> None:
    # A (0,2)-sequence: the first 2^k points of each pair fill every 2^a x 2^(k-a) box once.
    k = 8
    points = _native.sample_sequence("sobol", 11, 3, 9, 0, 2**k, 5)
    for pair in range(5):
        xy = points[:, pair]
        for a in range(k + 1):
            cells = np.floor(xy[:, 0] * 2**a) * 2 ** (k - a) + np.floor(xy[:, 1] * 2 ** (k - a))
            assert len(np.unique(cells)) == 2**k, (pair, a)


def test_pairs_are_decorrelated_across_pixels_and_dimensions() -> None:
    a = _native.sample_sequence("sobol", 2, 0, 0, 0, 4096, 4)
    b = _native.sample_sequence("sobol", 2, 1, 0, 0, 4096, 4)
    for pair in range(4):
        assert abs(np.corrcoef(a[:, pair, 0], b[:, pair, 0])[0, 1]) < 0.1
    assert abs(np.corrcoef(a[:, 0, 0], a[:, 1, 0])[0, 1]) < 0.1

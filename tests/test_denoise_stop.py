"""The denoised-change measure (service/denoise_stop.py): compared only across a doubling of
every pixel's samples, as bench/metrics.py's relMSE of the newer image against the kept one."""

from __future__ import annotations

import numpy as np
import pytest

from bench.metrics import relative_mse
from fiiray.service.denoise_stop import DenoisedChanges


def test_previews_are_compared_only_when_every_pixel_doubled_its_samples() -> None:
    rng = np.random.default_rng(5)
    images = [rng.uniform(0.0, 2.0, (6, 8, 3)).astype(np.float32) for _ in range(5)]
    changes = DenoisedChanges()
    assert changes.observe("j", 0, images[0]) is None  # some pixel has no sample yet
    assert changes.observe("j", 4, images[1]) is None  # the first kept
    assert changes.observe("j", 7, images[2]) is None  # not yet doubled: one tile moved on
    change = changes.observe("j", 8, images[3])
    assert change is not None
    assert change == pytest.approx(relative_mse(images[3], images[1]), rel=1e-6)
    assert changes.observe("j", 15, images[4]) is None  # now against 8: 16 needed
    changes.forget("j")
    assert changes.observe("j", 15, images[4]) is None  # kept afresh

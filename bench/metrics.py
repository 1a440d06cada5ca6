"""Image error measures shared by the benchmarks and the tests (numpy only, no plotting).

relMSE: mean over pixels and channels of (x - ref)^2 / (ref^2 + 0.01), the usual measure that
does not let bright pixels dominate.
"""

from __future__ import annotations

import numpy as np

EPSILON = 0.01


def relative_mse(image: np.ndarray, reference: np.ndarray) -> float:
    return float(np.mean((image - reference) ** 2 / (reference**2 + EPSILON)))

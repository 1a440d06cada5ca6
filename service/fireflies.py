"""The fireflies of a running job's merged image (fiiray.fireflies), for its status.

Status is asked for often (every progress event, every poll) and must not read a frame's
pixels: the farm loop works a job's report out when it checkpoints a frame that changed
(service/merged_frame.py), and status shows the latest.
"""

from __future__ import annotations

from typing import Any

from fiiray.fireflies import find_fireflies
from fiiray.service.merger import JobImage


def image_fireflies(image: JobImage) -> dict[str, Any] | None:
    """The report as the API gives it; None for light tracing (its splats carry no squares)."""
    if image.splat is not None:
        return None
    return find_fireflies(image.radiance, image.radiance_sq, image.samples).as_dict()

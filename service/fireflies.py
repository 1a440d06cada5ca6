"""The fireflies of each running job's merged image (fiiray.fireflies), for its status.

Status is asked for often (every progress event, every poll), the image changes only when a
chunk merges: a job's report is worked out once per image version, when status first asks.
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


class FireflyReports:
    def __init__(self) -> None:
        self._reports: dict[str, tuple[int, dict[str, Any] | None]] = {}

    def report(self, job_id: str, version: int, image: JobImage) -> dict[str, Any] | None:
        cached = self._reports.get(job_id)
        if cached is None or cached[0] != version:
            cached = (version, image_fireflies(image))
            self._reports[job_id] = cached
        return cached[1]

    def forget(self, job_id: str) -> None:
        self._reports.pop(job_id, None)

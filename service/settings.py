"""Every setting of the service, in one place: environment variables FIIRAY_<NAME> (or the
`.env`-style file given by FIIRAY_CONFIG), overridden by `fiiray serve` flags."""

from __future__ import annotations

import os
from pathlib import Path

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict

MIB = 1024**2


def _half_of_this_machine() -> int:
    # The merge buffers' default budget: what the machine can hold beside everything else.
    return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") // 2


class ServiceSettings(BaseSettings):
    model_config = SettingsConfigDict(
        env_prefix="FIIRAY_", env_file=os.environ.get("FIIRAY_CONFIG"), extra="ignore"
    )

    data_dir: Path = Field(Path("fiiray-data"), description="Scenes, checkpoints, images, Redis")
    redis_url: str | None = Field(None, description="External Redis; None = start one")
    # What workers are told to connect to when it differs from what the service uses (e.g. the
    # service reaches Redis on localhost, remote workers through the machine's address).
    public_redis_url: str | None = None
    api_token: str | None = Field(None, description="Bearer token; None = generate and store one")
    public_read: bool = Field(True, description="Read-only endpoints without a token")
    cors_origins: list[str] = Field(default_factory=list, description="Empty = CORS off")

    max_upload_bytes: int = 512 * MIB
    # Every other body is a small JSON document (a job is a few hundred bytes).
    max_request_bytes: int = Field(MIB, description="Largest body of a request but an upload")
    max_unpacked_bytes: int = 2048 * MIB
    max_bundle_files: int = 10_000
    max_width: int = 16384
    max_height: int = 16384
    max_spp: int = 1 << 20
    max_triangles: int = 50_000_000
    max_active_jobs: int = 100
    # Every active job's merged sums stay in the service's memory (service/merger.py: 64 bytes
    # a pixel, 88 for light tracing): all of them together must fit in this.
    max_merge_memory_bytes: int = Field(
        default_factory=_half_of_this_machine,
        description="Memory for the merged sums of every active job; default half the RAM",
    )
    # Per key (the admin's too): the most work one job may ask for, pixels x samples per pixel,
    # and how many of its jobs may be active at once.
    max_job_pixel_samples: int = 1 << 40
    max_active_jobs_per_key: int = 20

    # Scheduling. Chunks queued ahead of the workers: enough to keep them busy between two
    # dispatcher passes, few enough that a new high-priority job does not wait behind many.
    queue_ahead: int = 8
    heartbeat_interval: float = 2.0
    worker_timeout: float = 60.0  # a worker silent this long is gone; its chunks go elsewhere
    visibility_timeout: float = 120.0  # a chunk entry untouched this long is handed out again
    startup_grace: float = 10.0  # no timeouts judged this soon after the service starts
    checkpoint_interval: float = 1.0  # the preview refreshes at least this often

    def token_file(self) -> Path:
        return self.data_dir / "api-token"

    def keys_file(self) -> Path:
        # The API keys' hashes and roles (`fiiray keys`); the token above is the admin's.
        return self.data_dir / "api-keys.json"

    def redis_password_file(self) -> Path:
        # The embedded Redis's password, 0600 as the token: it guards all of the farm's state.
        return self.data_dir / "redis-password"

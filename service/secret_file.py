"""Secrets the farm generates once and keeps in its data folder (API token, Redis password)."""

from __future__ import annotations

import os
import secrets
from pathlib import Path


def read_or_create_secret(path: Path, nbytes: int = 32) -> tuple[str, bool]:
    """The secret stored at `path`, else a new random one stored there, readable by its owner
    only. Returns (secret, whether it was generated)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    secret = secrets.token_urlsafe(nbytes)
    try:
        # Created 0600 in one call: no moment in which another user could open it.
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        return path.read_text().strip(), False
    with os.fdopen(fd, "w") as f:
        f.write(secret + "\n")
    return secret, True

"""API keys with roles, kept in the farm's data folder beside its token.

A key is 256 random bits (`fiiray_` + 43 URL-safe characters), shown once when it is made; the
file keeps only its SHA-256. A slow password hash (argon2, scrypt) protects secrets a person
chose, which are few enough to guess; a key of 256 random bits is not, so its SHA-256 is as
safe to store and lets the service find a key by one dictionary lookup per request, where a
slow hash would cost tens of milliseconds on every call.

The file is written whole (to a temporary file, then renamed over) under an exclusive lock, so
`fiiray keys` and a running service may use it at once; the service re-reads it whenever it
changed, so a revoked key is refused from its next request.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import re
import secrets
import threading
import time
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from enum import StrEnum
from pathlib import Path

KEY_PREFIX = "fiiray_"
# The farm's own token (FIIRAY_API_TOKEN or data/api-token) acts as this admin.
TOKEN_NAME = "admin"
NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.@-]{0,63}")


class Role(StrEnum):
    ADMIN = "admin"  # everything
    SUBMIT = "submit"  # upload scenes, create jobs, steer its own jobs, read
    READ = "read"  # GET only
    WORKER = "worker"  # the farm's Redis URL and scene bundles: what a worker fetches


class KeyCommandError(ValueError):
    """A key command that cannot be done (a name taken, unknown or malformed)."""


@dataclass(frozen=True)
class Principal:
    """Who sent a request: a key's name and role."""

    name: str
    role: Role


@dataclass(frozen=True)
class KeyRecord:
    name: str
    role: Role
    sha256: str
    created_at: float


def key_digest(key: str) -> str:
    return hashlib.sha256(key.encode()).hexdigest()


class KeyStore:
    def __init__(self, path: Path) -> None:
        self.path = path
        self._lock = threading.Lock()
        self._stamp: tuple[int, int, int] | None = None
        self._by_digest: dict[str, KeyRecord] = {}

    # --- reading ------------------------------------------------------------------------------
    def _read(self) -> list[KeyRecord]:
        try:
            raw = json.loads(self.path.read_text())
        except FileNotFoundError:
            return []
        return [
            KeyRecord(k["name"], Role(k["role"]), k["sha256"], float(k["created_at"]))
            for k in raw["keys"]
        ]

    def records(self) -> list[KeyRecord]:
        return sorted(self._read(), key=lambda k: k.name)

    def lookup(self, key: str) -> KeyRecord | None:
        """The record of `key`, from the file as it is now (re-read when it changed)."""
        try:
            st = self.path.stat()
            stamp: tuple[int, int, int] | None = (st.st_ino, st.st_mtime_ns, st.st_size)
        except FileNotFoundError:
            stamp = None
        with self._lock:
            if stamp != self._stamp:
                self._by_digest = {k.sha256: k for k in self._read()}
                self._stamp = stamp
            return self._by_digest.get(key_digest(key))

    # --- writing ------------------------------------------------------------------------------
    @contextlib.contextmanager
    def _exclusive(self) -> Iterator[list[KeyRecord]]:
        """The records, to change in place; written back when the block ends without error."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        lock_path = self.path.with_name(self.path.name + ".lock")
        fd = os.open(lock_path, os.O_WRONLY | os.O_CREAT, 0o600)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
            records = self._read()
            yield records
            tmp = self.path.with_name(self.path.name + ".tmp")
            out = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
            with os.fdopen(out, "w") as f:
                json.dump({"keys": [asdict(r) for r in records]}, f, indent=2)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, self.path)
        finally:
            os.close(fd)

    def create(self, name: str, role: Role) -> str:
        """Make a key; returns it (the only time it is seen: only its hash is stored)."""
        if not NAME_PATTERN.fullmatch(name):
            raise KeyCommandError(
                f"key name {name!r}: use 1 to 64 letters, digits and . _ @ -, "
                "starting with a letter or digit"
            )
        if name == TOKEN_NAME:
            raise KeyCommandError(f"key name {name!r} is the farm token's: choose another name")
        key = KEY_PREFIX + secrets.token_urlsafe(32)
        with self._exclusive() as records:
            if any(r.name == name for r in records):
                raise KeyCommandError(
                    f"a key named {name!r} exists: revoke it first or choose another"
                )
            records.append(KeyRecord(name, role, key_digest(key), time.time()))
        return key

    def revoke(self, name: str) -> None:
        with self._exclusive() as records:
            found = [r for r in records if r.name == name]
            if not found:
                known = ", ".join(r.name for r in records) or "none"
                raise KeyCommandError(f"no key named {name!r} (keys: {known})")
            records.remove(found[0])

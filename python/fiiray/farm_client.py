"""What `fiiray submit` and `fiiray jobs` share: which farm and key to use, and its HTTP API.

The server and the key come from, in this order: --server / --token, the environment
(FIIRAY_SERVER, FIIRAY_API_TOKEN), then a TOML file, FIIRAY_CLIENT_CONFIG or
~/.config/fiiray/client.toml ($XDG_CONFIG_HOME), holding `server = "..."` and `token = "..."`.
The server defaults to the local farm that `fiiray serve` starts.
"""

from __future__ import annotations

import argparse
import os
import stat
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fiiray.cli_errors import EXIT_FAILURE, EXIT_USAGE, CliError

DEFAULT_SERVER = "http://127.0.0.1:8000"
CONFIG_KEYS = ("server", "token")


def config_path() -> Path:
    explicit = os.environ.get("FIIRAY_CLIENT_CONFIG")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CONFIG_HOME") or Path.home() / ".config"
    return Path(base) / "fiiray" / "client.toml"


def add_connection_arguments(parser: argparse.ArgumentParser) -> None:
    where = "$FIIRAY_SERVER, else the config file's server"
    parser.add_argument(
        "--server", metavar="URL", help=f"the farm's API (default: {where}, else {DEFAULT_SERVER})"
    )
    parser.add_argument(
        "--token",
        metavar="KEY",
        help="API key: the farm's token or one from `fiiray keys create` (default: "
        f"$FIIRAY_API_TOKEN, else the config file's token; config file: {config_path()})",
    )


def _read_config(path: Path) -> dict[str, str]:
    if not path.exists():
        if "FIIRAY_CLIENT_CONFIG" in os.environ:
            raise CliError(f"FIIRAY_CLIENT_CONFIG names {path}, which does not exist")
        return {}
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
        raise CliError(f"config file {path}: {e}") from None
    unknown = sorted(set(data) - set(CONFIG_KEYS))
    if unknown:
        raise CliError(
            f"config file {path}: unknown key(s) {', '.join(unknown)}; "
            f"it holds {' and '.join(CONFIG_KEYS)}"
        )
    for key, value in data.items():
        if not isinstance(value, str):
            raise CliError(f'config file {path}: {key} must be a string, e.g. {key} = "..."')
    if "token" in data and path.stat().st_mode & (stat.S_IRGRP | stat.S_IROTH):
        print(
            f"fiiray: warning: {path} holds an API key and others may read it: chmod 600 {path}",
            file=sys.stderr,
        )
    return data


@dataclass(frozen=True)
class Connection:
    server: str
    token: str | None


def connection(args: argparse.Namespace) -> Connection:
    """The server and key the arguments, the environment or the config file give."""
    server = args.server or os.environ.get("FIIRAY_SERVER")
    token = args.token or os.environ.get("FIIRAY_API_TOKEN")
    if not (server and token):
        config = _read_config(config_path())
        server = server or config.get("server")
        token = token or config.get("token")
    return Connection((server or DEFAULT_SERVER).rstrip("/"), token)


def detail(response: Any) -> str:
    """An error answer's message: a 422's errors joined, naming their fields."""
    try:
        message = response.json().get("detail")
    except ValueError:
        return response.text
    if isinstance(message, list):
        return "; ".join(f"{'.'.join(map(str, d.get('loc', [])))}: {d.get('msg')}" for d in message)
    return str(message)


class FarmClient:
    """The farm's API over httpx; every failure a CliError naming what was refused and why."""

    def __init__(self, conn: Connection, *, need_token: bool = True) -> None:
        import httpx

        if need_token and not conn.token:
            raise CliError(
                "no API key: pass --token, set FIIRAY_API_TOKEN, or put "
                f'token = "..." in {config_path()}'
            )
        self.server = conn.server
        headers = {"Authorization": f"Bearer {conn.token}"} if conn.token else {}
        self._http = httpx.Client(base_url=conn.server, headers=headers, timeout=300)
        self._errors = httpx.HTTPError

    def __enter__(self) -> FarmClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self._http.close()

    def request(self, method: str, path: str, what: str, **kwargs: Any) -> Any:
        """The answer to `method path`; `what` names the action in the error, e.g. 'job'."""
        try:
            response = self._http.request(method, f"/api/v1{path}", **kwargs)
        except self._errors as e:
            raise CliError(f"cannot reach {self.server}: {e}", EXIT_FAILURE) from None
        if response.status_code >= 400:
            code = EXIT_FAILURE if response.status_code in (404, 409, 503) else EXIT_USAGE
            raise CliError(f"{what} refused ({response.status_code}): {detail(response)}", code)
        return response

    def json(self, method: str, path: str, what: str, **kwargs: Any) -> Any:
        return self.request(method, path, what, **kwargs).json()

    def save(self, path: str, what: str, output: Path, **params: Any) -> None:
        """Write what GET `path` answers to `output`."""
        response = self.request("GET", path, f"{what} ({output.name})", params=params)
        output.write_bytes(response.content)
        print(f"wrote {output}")

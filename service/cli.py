"""`fiiray serve`: the API, the scheduler and merger, Redis (unless one is given) and workers."""

from __future__ import annotations

import argparse
import contextlib
import errno
import os
import signal
import socket
import subprocess
import sys
from pathlib import Path
from types import FrameType
from urllib.parse import quote, urlsplit, urlunsplit

from fiiray.service.child_process import die_with_parent
from fiiray.service.secret_file import read_or_create_secret


def add_parser(sub: argparse._SubParsersAction) -> None:
    s = sub.add_parser("serve", help="run a render farm: API, viewer, scheduler, Redis, workers")
    s.add_argument("--host", default="127.0.0.1", help="address to listen on (0.0.0.0: all)")
    s.add_argument("--port", type=int, default=8000)
    s.add_argument(
        "--data", type=Path, help="data folder (default: $FIIRAY_DATA_DIR or ./fiiray-data)"
    )
    s.add_argument(
        "--workers",
        type=int,
        default=1,
        help="local workers sharing this machine's cores (0: API, merger and Redis only)",
    )
    s.add_argument(
        "--redis", metavar="URL", help="external Redis (default: $FIIRAY_REDIS_URL, else start one)"
    )
    s.set_defaults(func=cmd_serve)


def _reachable_host(host: str) -> str:
    # What other machines should use to reach a service listening on all addresses.
    return socket.getfqdn() if host in ("0.0.0.0", "::", "") else host


def _listen(host: str, port: int) -> socket.socket:
    """The API's socket, bound before anything else starts: a port in use then fails before a
    token is printed or Redis started, and no other process can take the port meanwhile."""
    from fiiray.cli_errors import CliError

    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    # IPPROTO_TCP named, not left 0: asyncio turns Nagle's algorithm off only on connections
    # whose socket says TCP, and with it on every answer after a connection's first waited
    # about 40 ms for the client's delayed acknowledgement (headers and body are two writes).
    sock = socket.socket(family, socket.SOCK_STREAM, socket.IPPROTO_TCP)
    # As uvicorn does: a restart need not wait for the last run's connections to time out.
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except OverflowError:
        sock.close()
        raise CliError(f"--port {port} is not a port number: give one from 1 to 65535") from None
    except OSError as e:
        sock.close()
        if e.errno == errno.EADDRINUSE:
            raise CliError(
                f"port {port} on {host} is already in use (another fiiray serve?): "
                "choose another with --port",
                1,
            ) from None
        raise CliError(
            f"cannot listen on {host} port {port}: {e.strerror}; "
            "choose the address with --host and the port with --port",
            1,
        ) from None
    return sock


def _without_password(url: str) -> str:
    # What serve prints: its output ends up in terminals' scrollback and service logs.
    parts = urlsplit(url)
    if parts.password is None:
        return url
    netloc = parts.netloc.rsplit("@", 1)[1]
    return urlunsplit(parts._replace(netloc=f"{parts.username or ''}:***@{netloc}"))


class _Terminated(Exception):
    """SIGTERM, raised in the main thread so that it stops what `serve` started, as Ctrl-C does.

    uvicorn catches SIGTERM itself, shuts down, then raises the signal again with the handler
    that was there before it: without this one the default handler would end the process before
    its workers are stopped, and they would go on with parent 1.
    """


def _on_sigterm(signum: int, frame: FrameType | None) -> None:
    # Once: a second SIGTERM must not cut the shutdown short and orphan the workers after all.
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    raise _Terminated


def cmd_serve(args: argparse.Namespace) -> int:
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        _serve(args)
    except _Terminated:
        pass
    finally:
        signal.signal(signal.SIGTERM, previous)
    return 0


def _serve(args: argparse.Namespace) -> None:
    import uvicorn

    from fiiray.cli_errors import CliError
    from fiiray.service.app import create_app
    from fiiray.service.redis_server import RedisServer
    from fiiray.service.settings import ServiceSettings

    listener = _listen(args.host, args.port)
    port = listener.getsockname()[1]  # --port 0: the one the system picked
    overrides: dict[str, object] = {}
    if args.data is not None:
        overrides["data_dir"] = args.data
    if args.redis is not None:
        overrides["redis_url"] = args.redis
    settings = ServiceSettings(**overrides)
    settings.data_dir.mkdir(parents=True, exist_ok=True)
    embedded: RedisServer | None = None
    workers: list[subprocess.Popen[bytes]] = []
    try:
        redis_url = settings.redis_url
        worker_redis_url = settings.public_redis_url
        redis_shown = None if redis_url is None else _without_password(redis_url)
        if redis_url is None:
            # Always a password: on loopback too, any local user could read and forge the farm.
            password, _ = read_or_create_secret(settings.redis_password_file(), 24)
            # Remote workers need to reach the embedded Redis too: listen where the API listens.
            local_only = args.host in ("127.0.0.1", "localhost", "::1")
            embedded = RedisServer(
                settings.data_dir / "redis",
                host="127.0.0.1" if local_only else "0.0.0.0",
                password=password,
            )
            try:
                embedded.start()
            except RuntimeError as e:
                raise CliError(f"cannot start the embedded Redis: {e}", 1) from None
            auth = f":{quote(password, safe='')}@"
            reachable = "127.0.0.1" if local_only else _reachable_host(args.host)
            redis_url = f"redis://{auth}127.0.0.1:{embedded.port}/0"
            if worker_redis_url is None and not local_only:
                worker_redis_url = f"redis://{auth}{reachable}:{embedded.port}/0"
            redis_shown = (
                f"redis://{reachable}:{embedded.port}/0 "
                f"(password in {settings.redis_password_file().resolve()})"
            )
        app = create_app(settings, redis_url, worker_redis_url)
        token = app.state.api_token
        api_url = f"http://{_reachable_host(args.host)}:{port}"
        print(f"fiiRay farm: viewer {api_url}/", flush=True)
        print(f"  API token: {token} (the admin's key; `fiiray keys` makes others)", flush=True)
        print(f"  Redis: {redis_shown}", flush=True)
        print(f"  data: {settings.data_dir.resolve()}", flush=True)
        cores = os.cpu_count() or 1
        # Secrets by environment, which only their owner can read (/proc/PID/environ is 0400);
        # anyone sees command lines in `ps`.
        env = {**os.environ, "FIIRAY_API_TOKEN": token, "FIIRAY_REDIS_URL": redis_url}
        local_api = f"http://127.0.0.1:{port}"
        for _ in range(max(0, args.workers)):
            threads = max(1, cores // args.workers) if args.workers > 1 else 0
            workers.append(
                subprocess.Popen(
                    [
                        sys.executable,
                        "-m",
                        "fiiray.cli",
                        "worker",
                        "--api",
                        local_api,
                        "--threads",
                        str(threads),
                    ],
                    env=env,
                    # Even a SIGKILL of serve must not leave them rendering for nobody.
                    preexec_fn=die_with_parent(),
                )
            )
        server = uvicorn.Server(uvicorn.Config(app, log_level="warning"))
        # As uvicorn.run: uvicorn re-raises the Ctrl-C it handled, and that is how one stops it.
        with contextlib.suppress(KeyboardInterrupt):
            server.run(sockets=[listener])
    finally:
        listener.close()
        for w in workers:
            w.terminate()
        for w in workers:
            try:
                w.wait(timeout=20)
            except subprocess.TimeoutExpired:
                w.kill()
        if embedded is not None:
            embedded.stop()

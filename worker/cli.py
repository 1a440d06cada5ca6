"""`fiiray worker --api URL --token T [--redis URL] [--threads N]`."""

from __future__ import annotations

import argparse
import logging
import os
import shutil
import signal
import tempfile
from pathlib import Path
from types import FrameType

MIB = 1024**2


def add_parser(sub: argparse._SubParsersAction) -> None:
    w = sub.add_parser("worker", help="render chunks for a farm")
    w.add_argument(
        "--api", required=True, metavar="URL", help="the farm's API, e.g. http://host:8000"
    )
    w.add_argument(
        "--token",
        default=os.environ.get("FIIRAY_API_TOKEN"),
        help="API token (default: $FIIRAY_API_TOKEN)",
    )
    w.add_argument(
        "--redis",
        metavar="URL",
        default=os.environ.get("FIIRAY_REDIS_URL"),
        help="Redis URL (default: $FIIRAY_REDIS_URL, else ask the API)",
    )
    w.add_argument("--threads", type=int, default=0, help="render threads (0 = all cores)")
    w.add_argument(
        "--slots", type=int, default=2, help="chunks rendered at once, each on all threads"
    )
    w.add_argument("--heartbeat", type=float, default=5.0, metavar="SECONDS")
    w.add_argument(
        "--shutdown-grace",
        type=float,
        default=10.0,
        metavar="SECONDS",
        help="on SIGTERM, how long the current chunk may still run before it is handed back",
    )
    w.add_argument(
        "--cache", type=Path, help="folder for downloaded scenes (default: a temporary one)"
    )
    w.add_argument(
        "--scene-memory",
        type=int,
        default=8192,
        metavar="MIB",
        help="memory for loaded scenes before the least recently used is dropped",
    )
    w.set_defaults(func=cmd_worker)


def cmd_worker(args: argparse.Namespace) -> int:
    from fiiray.cli_errors import CliError
    from fiiray.worker.api_client import ApiClient, ApiError
    from fiiray.worker.loop import Worker, WorkerOptions, new_worker_id
    from fiiray.worker.redis_link import RedisLink
    from fiiray.worker.scene_cache import SceneCache

    if not args.token:
        raise CliError("no API token: pass --token or set FIIRAY_API_TOKEN")
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")
    logging.getLogger("httpx").setLevel(logging.WARNING)
    api = ApiClient(args.api, args.token)
    try:
        redis_url = args.redis or api.redis_url()
    except (ApiError, OSError) as e:
        raise CliError(f"cannot ask {args.api} which Redis to use: {e}") from None
    cache = args.cache or Path(tempfile.mkdtemp(prefix="fiiray-worker-"))
    worker_id = new_worker_id()
    worker = Worker(
        # Told by the API: ask it again when that Redis stops answering (the farm moved it).
        RedisLink(redis_url, locate=None if args.redis else api.redis_url),
        SceneCache(cache / worker_id, api, args.scene_memory * MIB),
        WorkerOptions(
            threads=args.threads,
            slots=args.slots,
            heartbeat_interval=args.heartbeat,
            shutdown_grace=args.shutdown_grace,
        ),
        worker_id,
    )

    def on_signal(signum: int, frame: FrameType | None) -> None:
        worker.request_stop()

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    logging.getLogger("fiiray.worker").info("worker %s serving %s", worker_id, args.api)
    try:
        worker.run()
    finally:
        api.close()
        shutil.rmtree(cache / worker_id, ignore_errors=True)
        if args.cache is None:
            shutil.rmtree(cache, ignore_errors=True)
    return 0

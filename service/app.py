"""The FastAPI application: routers per resource, the farm loop, the viewer at `/`."""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path

import redis
from fastapi import FastAPI
from fastapi.exceptions import RequestValidationError
from fastapi.middleware.cors import CORSMiddleware
from fastapi.staticfiles import StaticFiles

from fiiray import __version__
from fiiray.bundles import BundleLimits
from fiiray.service import api_document
from fiiray.service.auth import SUBMIT, Authenticator, resolve_token
from fiiray.service.farm import Farm
from fiiray.service.keys import KeyStore
from fiiray.service.request_gate import BodyLimit, RequestGate
from fiiray.service.routers import colour, jobs, scenes, workers
from fiiray.service.scene_store import SceneStore
from fiiray.service.security_headers import SecurityHeaders
from fiiray.service.settings import ServiceSettings
from fiiray.service.unrouted import fallback_route
from fiiray.service.validation_errors import request_validation_error

# The viewer's files sit beside this package, in the source tree and in the installed wheel.
WEB_DIR = Path(__file__).resolve().parent.parent / "web"
# An upload's multipart body holds the file and its framing (boundaries, part headers); the
# endpoint holds the file itself to FIIRAY_MAX_UPLOAD_BYTES exactly.
MULTIPART_FRAMING_BYTES = 64 * 1024
ROUTERS = (scenes.router, jobs.router, workers.router, colour.router)


def create_app(
    settings: ServiceSettings, redis_url: str, worker_redis_url: str | None = None
) -> FastAPI:
    """The API for a farm whose state lives in the Redis at `redis_url` and in
    settings.data_dir; `worker_redis_url` is what /api/v1/farm tells workers (default the
    same)."""
    settings.data_dir.mkdir(parents=True, exist_ok=True)
    client = redis.Redis.from_url(redis_url, health_check_interval=10)

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        app.state.farm.start()
        try:
            yield
        finally:
            app.state.farm.stop()
            client.close()

    app = FastAPI(
        title="fiiRay farm",
        version=__version__,
        description="Upload scenes, submit render jobs, follow them and fetch their images.",
        lifespan=lifespan,
        generate_unique_id_function=api_document.operation_id,
    )
    api_document.install(app, ROUTERS, settings.public_read)
    app.add_exception_handler(RequestValidationError, request_validation_error)
    app.state.settings = settings
    app.state.api_token, _ = resolve_token(settings)
    app.state.auth = Authenticator(app.state.api_token, KeyStore(settings.keys_file()))
    app.state.worker_redis_url = worker_redis_url or redis_url
    app.state.farm = Farm(settings, client)
    app.state.scenes = SceneStore(
        settings.data_dir / "scenes",
        BundleLimits(
            max_unpacked_bytes=settings.max_unpacked_bytes, max_files=settings.max_bundle_files
        ),
        settings.max_triangles,
    )
    # Added before CORS, so that CORS wraps it and its refusals carry CORS headers too.
    app.add_middleware(
        RequestGate,
        default=BodyLimit(settings.max_request_bytes, "FIIRAY_MAX_REQUEST_BYTES"),
        routes={
            ("POST", scenes.router.prefix): BodyLimit(
                settings.max_upload_bytes, "FIIRAY_MAX_UPLOAD_BYTES", MULTIPART_FRAMING_BYTES
            )
        },
        # Only job submissions and uploads take a body.
        body_access=SUBMIT,
    )
    if settings.cors_origins:
        app.add_middleware(
            CORSMiddleware,
            allow_origins=settings.cors_origins,
            allow_methods=["*"],
            allow_headers=["Authorization", "Content-Type"],
        )
    # Outermost, so that every answer carries them, the gate's refusals included.
    app.add_middleware(SecurityHeaders)
    for router in ROUTERS:
        app.include_router(router)
    app.router.routes.append(fallback_route(ROUTERS))
    app.mount("/", StaticFiles(directory=WEB_DIR, html=True), name="viewer")
    return app

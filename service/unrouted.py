"""Answers for requests to /api paths that no endpoint takes.

The viewer is mounted at `/` and matches every path, so without this a method that an API path
does not take (`PUT /api/v1/jobs`) reached the static files, which answered 405 with their own
`Allow: GET, HEAD`, and an unknown API path got the viewer's 404. Starlette's own 405 names
only one route's methods, where a path often has several (GET and POST /api/v1/jobs).
"""

from __future__ import annotations

from collections.abc import Sequence

from fastapi import APIRouter
from starlette.requests import Request
from starlette.responses import JSONResponse
from starlette.routing import Route

API_PREFIX = "/api"
# Every method the fallback takes (Starlette's Route takes only GET unless told).
HTTP_METHODS = ["GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS", "TRACE"]


def fallback_route(routers: Sequence[APIRouter]) -> Route:
    """A route taking every method on every /api path, answering 405 with the methods that
    `routers` take on the path (Allow), else 404. Add it after the routers (a route that
    matches path and method comes first) and before the viewer's mount."""
    routes = [r for router in routers for r in router.routes if isinstance(r, Route)]

    async def unrouted(request: Request) -> JSONResponse:
        path = request.url.path
        allowed = sorted(
            {m for r in routes if r.methods and r.path_regex.match(path) for m in r.methods}
        )
        if allowed:
            return JSONResponse(
                {"detail": f"{request.method} is not allowed on {path}: use {', '.join(allowed)}"},
                405,
                headers={"Allow": ", ".join(allowed)},
            )
        return JSONResponse({"detail": f"no endpoint {path}: the API is described at /docs"}, 404)

    return Route(
        f"{API_PREFIX}/{{path:path}}", unrouted, methods=HTTP_METHODS, include_in_schema=False
    )

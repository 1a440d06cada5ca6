"""The gate every HTTP request passes before any of its body is read.

FastAPI reads and parses a body before it runs an endpoint's dependencies, the token check
among them, so without this gate a client without the token could make the service hold
hundreds of megabytes (or spool them to disk) before hearing 401, and an oversize upload was
refused only once it had all arrived. The gate, outside the app:

- lets a request without a body through (its endpoint checks the key if it needs one);
- refuses a body that comes without a valid key, or with a key whose role may not send one,
  from the headers alone (every endpoint that takes a body needs the `body_access` roles);
- refuses at once a body whose Content-Length is above its endpoint's limit;
- counts a body's bytes as the app reads them and answers 413 as soon as the limit is passed
  (chunked bodies declare no length): the app then sees the client as gone.

The limits are the gate's own rather than Starlette's `max_body_size` because that one refuses
by Content-Length only when the app first reads the body, so an endpoint that takes no body
(cancel, say) would act and only then have its answer replaced by 413, and its message names
neither the limit nor the setting that changes it.

What the client still sends after a refusal, uvicorn reads and discards, so an honest client
that sends its whole body before reading the answer still gets it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from fastapi import HTTPException, status
from starlette.datastructures import Headers
from starlette.responses import JSONResponse
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from fiiray.service.auth import Access, bearer_token


@dataclass(frozen=True)
class BodyLimit:
    max_bytes: int
    setting: str  # the environment variable that changes it, for the 413's message
    # Bytes allowed beyond max_bytes for what wraps the content (an upload's multipart
    # boundaries and part headers); the endpoint holds the content itself to max_bytes.
    framing: int = 0

    @property
    def allowed(self) -> int:
        return self.max_bytes + self.framing

    def refusal(self, declared: int | None) -> HTTPException:
        size = f"of {declared:,} bytes " if declared is not None else ""
        return HTTPException(
            status.HTTP_413_CONTENT_TOO_LARGE,
            f"the request body {size}is larger than this endpoint's limit of "
            f"{self.max_bytes:,} bytes (setting {self.setting})",
        )


def _declared_length(headers: Headers) -> int | None:
    value = headers.get("content-length")
    # uvicorn has answered 400 already to a Content-Length that is not a number.
    return int(value) if value is not None and value.strip().isdigit() else None


async def _answer(scope: Scope, receive: Receive, send: Send, error: HTTPException) -> None:
    # The farm's own error format, {"detail": message}, as the endpoints answer.
    response = JSONResponse({"detail": error.detail}, error.status_code, headers=error.headers)
    await response(scope, receive, send)


class RequestGate:
    def __init__(
        self,
        app: ASGIApp,
        default: BodyLimit,
        routes: Mapping[tuple[str, str], BodyLimit],
        body_access: Access,
    ) -> None:
        """`routes` maps (method, path) to the limit of an endpoint whose bodies may be larger
        (or must be smaller) than `default`; `body_access` admits who may send a body."""
        self.app = app
        self.body_access = body_access
        self.default = default
        self.routes = routes

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        headers = Headers(scope=scope)
        declared = _declared_length(headers)
        has_body = declared != 0 if declared is not None else "transfer-encoding" in headers
        if not has_body:
            await self.app(scope, receive, send)
            return
        principal = scope["app"].state.auth.authenticate(bearer_token(headers.get("authorization")))
        refusal = (
            principal
            if isinstance(principal, HTTPException)
            else self.body_access.refusal(principal)
        )
        if refusal is not None:
            await _answer(scope, receive, send, refusal)
            return
        # A trailing slash would only earn a redirect to the same endpoint.
        path = scope["path"].rstrip("/") or "/"
        limit = self.routes.get((scope["method"], path), self.default)
        if declared is not None and declared > limit.allowed:
            await _answer(scope, receive, send, limit.refusal(declared))
            return
        await _CountedRequest(self.app, limit)(scope, receive, send)


class _CountedRequest:
    """One request whose body is counted as the app reads it."""

    def __init__(self, app: ASGIApp, limit: BodyLimit) -> None:
        self.app = app
        self.limit = limit
        self.received = 0
        self.over = False  # the limit was passed: the app is told the client left
        self.answered = False  # ... and the gate answered 413 (the app had not started to)
        self.started = False

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        async def counted_receive() -> Message:
            if self.over:
                return {"type": "http.disconnect"}
            message = await receive()
            if message["type"] == "http.request":
                self.received += len(message.get("body", b""))
                if self.received > self.limit.allowed:
                    self.over = True
                    if not self.started:
                        self.answered = True
                        await _answer(scope, receive, send, self.limit.refusal(None))
                    return {"type": "http.disconnect"}
            return message

        async def guarded_send(message: Message) -> None:
            if self.answered:
                return  # what the app says about the "disconnect" goes nowhere
            if message["type"] == "http.response.start":
                self.started = True
            await send(message)

        try:
            await self.app(scope, counted_receive, guarded_send)
        except Exception:
            # The app's failure to read a body it was refused is no error of the service.
            if not self.answered:
                raise

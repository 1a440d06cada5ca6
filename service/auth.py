"""Bearer-token authentication: mutating and worker endpoints always, reads when configured."""

from __future__ import annotations

import hmac
from typing import Annotated

from fastapi import Depends, HTTPException, Request, status
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from fastapi.security.utils import get_authorization_scheme_param

from fiiray.service.secret_file import read_or_create_secret
from fiiray.service.settings import ServiceSettings

_bearer = HTTPBearer(auto_error=False, description="The farm's API token")


def resolve_token(settings: ServiceSettings) -> tuple[str, bool]:
    """The token to require: FIIRAY_API_TOKEN / the config file, else the one stored under the
    data directory, else a new one stored there. Returns (token, whether it was generated)."""
    if settings.api_token:
        return settings.api_token, False
    return read_or_create_secret(settings.token_file())


def bearer_token(authorization: str | None) -> str | None:
    """The token of an 'Authorization: Bearer <token>' header value, read as HTTPBearer does
    (for the request gate, which sees only headers)."""
    scheme, credentials = get_authorization_scheme_param(authorization)
    if not (authorization and credentials) or scheme.lower() != "bearer":
        return None
    return credentials


def token_refusal(token: str | None, expected: str) -> HTTPException | None:
    """The answer to a request bearing `token` (401 none, 403 a wrong one), or None if it may
    go on."""
    if token is None:
        return HTTPException(
            status.HTTP_401_UNAUTHORIZED,
            "missing API token: send the header 'Authorization: Bearer <token>' "
            "(`fiiray serve` prints the token)",
            headers={"WWW-Authenticate": "Bearer"},
        )
    # Constant-time comparison, so the response time does not reveal how much of it matched.
    if not hmac.compare_digest(token.encode(), expected.encode()):
        return HTTPException(status.HTTP_403_FORBIDDEN, "wrong API token")
    return None


def _check(request: Request, credentials: HTTPAuthorizationCredentials | None) -> None:
    token = None if credentials is None else credentials.credentials
    refusal = token_refusal(token, request.app.state.api_token)
    if refusal is not None:
        raise refusal


def require_token(
    request: Request,
    credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(_bearer)],
) -> None:
    _check(request, credentials)


def require_token_to_read(
    request: Request,
    credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(_bearer)],
) -> None:
    if not request.app.state.settings.public_read:
        _check(request, credentials)


Writer = Depends(require_token)
Reader = Depends(require_token_to_read)

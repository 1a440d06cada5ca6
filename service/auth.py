"""Bearer-token authentication: mutating and worker endpoints always, reads when configured."""

from __future__ import annotations

import hmac
import secrets
from typing import Annotated

from fastapi import Depends, HTTPException, Request, status
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from fiiray.service.settings import ServiceSettings

_bearer = HTTPBearer(auto_error=False, description="The farm's API token")


def resolve_token(settings: ServiceSettings) -> tuple[str, bool]:
    """The token to require: FIIRAY_API_TOKEN / the config file, else the one stored under the
    data directory, else a new one stored there. Returns (token, whether it was generated)."""
    if settings.api_token:
        return settings.api_token, False
    path = settings.token_file()
    if path.exists():
        return path.read_text().strip(), False
    token = secrets.token_urlsafe(32)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.touch(mode=0o600)
    path.write_text(token + "\n")
    return token, True


def _check(request: Request, credentials: HTTPAuthorizationCredentials | None) -> None:
    if credentials is None:
        raise HTTPException(
            status.HTTP_401_UNAUTHORIZED,
            "missing API token: send the header 'Authorization: Bearer <token>' "
            "(`fiiray serve` prints the token)",
            headers={"WWW-Authenticate": "Bearer"},
        )
    expected: str = request.app.state.api_token
    # Constant-time comparison, so the response time does not reveal how much of it matched.
    if not hmac.compare_digest(credentials.credentials.encode(), expected.encode()):
        raise HTTPException(status.HTTP_403_FORBIDDEN, "wrong API token")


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

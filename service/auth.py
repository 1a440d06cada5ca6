"""Who may call what: API keys with roles (service/keys.py), and the farm's token, which is the
admin's key (a one-person farm needs nothing else).

Each endpoint depends on one Access (READ, SUBMIT, WORKER): the roles it admits. Reads are open
to anyone while FIIRAY_PUBLIC_READ=true. No key: 401; an unknown or revoked key: 401; a key
whose role the endpoint does not admit: 403 naming the roles it needs. The OpenAPI document
states each endpoint's roles (service/api_document.py reads them from its Access).
"""

from __future__ import annotations

import hmac
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Annotated, Any

from fastapi import Depends, HTTPException, Request, status
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from fastapi.security.utils import get_authorization_scheme_param

from fiiray.service.keys import TOKEN_NAME, KeyStore, Principal, Role
from fiiray.service.secret_file import read_or_create_secret
from fiiray.service.settings import ServiceSettings

_bearer = HTTPBearer(
    auto_error=False,
    description="An API key (`fiiray keys create`), or the farm's token, which is the admin's",
)
# Whoever reads while reads are public: a reader with no name, who owns no job.
ANONYMOUS = Principal("", Role.READ)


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


class Authenticator:
    """The farm's token and its key store: who a bearer token is."""

    def __init__(self, token: str, keys: KeyStore) -> None:
        self.token = token
        self.keys = keys

    def authenticate(self, token: str | None) -> Principal | HTTPException:
        """The key's principal, or the 401 to answer."""
        if token is None:
            return HTTPException(
                status.HTTP_401_UNAUTHORIZED,
                "missing API key: send the header 'Authorization: Bearer <key>' "
                "(`fiiray keys create` makes one; `fiiray serve` prints the admin token)",
                headers={"WWW-Authenticate": "Bearer"},
            )
        # Constant-time comparison, so the response time does not reveal how much matched.
        if hmac.compare_digest(token.encode(), self.token.encode()):
            return Principal(TOKEN_NAME, Role.ADMIN)
        record = self.keys.lookup(token)
        if record is None:
            return HTTPException(
                status.HTTP_401_UNAUTHORIZED,
                "unknown or revoked API key: ask the farm's admin for one (`fiiray keys list`)",
                headers={"WWW-Authenticate": "Bearer"},
            )
        return Principal(record.name, record.role)


@dataclass(frozen=True)
class Access:
    """The roles an endpoint admits; `readable`: anyone's while FIIRAY_PUBLIC_READ=true."""

    roles: tuple[Role, ...]
    readable: bool = False
    depends: Any = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "depends", Depends(self._dependency()))

    def describe(self) -> str:
        *others, last = self.roles
        return f"{', '.join(others)} or {last}" if others else last

    def refusal(self, principal: Principal) -> HTTPException | None:
        if principal.role in self.roles:
            return None
        return HTTPException(
            status.HTTP_403_FORBIDDEN,
            f"key '{principal.name}' has role {principal.role}; this needs role {self.describe()}",
        )

    def check(self, request: Request, token: str | None) -> Principal:
        if self.readable and request.app.state.settings.public_read:
            return ANONYMOUS
        principal = request.app.state.auth.authenticate(token)
        if isinstance(principal, HTTPException):
            raise principal
        refusal = self.refusal(principal)
        if refusal is not None:
            raise refusal
        return principal

    def _dependency(self) -> Callable[..., Principal]:
        # A function (not this object's __call__), so that FastAPI resolves its annotations;
        # api_document finds the Access through its attribute.
        def check_access(
            request: Request,
            credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(_bearer)],
        ) -> Principal:
            return self.check(request, None if credentials is None else credentials.credentials)

        check_access.access = self  # type: ignore[attr-defined]
        return check_access


READ = Access((Role.ADMIN, Role.SUBMIT, Role.READ), readable=True)
SUBMIT = Access((Role.ADMIN, Role.SUBMIT))
# The worker's calls: the Redis URL (with its password) and bundles; nobody else needs them.
WORKER = Access((Role.ADMIN, Role.WORKER))

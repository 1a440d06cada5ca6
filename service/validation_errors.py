"""The farm's 422s: FastAPI's array of error objects, for the models' checks and the farm's own.

Every 422 has one body, `{"detail": [{"loc": [...], "msg": ..., "type": ...}]}` (the document's
HTTPValidationError), so a client generated from the document reads any 422's message, and
`loc` names the field; every other error is `{"detail": "<message>"}` (ErrorMessage).

Python's JSON parser reads NaN and Infinity, the models refuse them, and FastAPI's own handler
then fails to write the error (its echo of the input is not JSON) and answers 500. This handler
answers the same array of error objects (the `loc` names the field), with every non-finite
number in it written as the string the client sent.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from fastapi import Request, status
from fastapi.encoders import jsonable_encoder
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse


def _json_safe(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return "NaN" if math.isnan(value) else ("Infinity" if value > 0 else "-Infinity")
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_json_safe(v) for v in value]
    return value


def unprocessable(loc: Sequence[str], message: str) -> RequestValidationError:
    """A 422 the farm raises after the models' checks passed (an unknown scene, a limit of this
    farm): `loc` is the field's path in the body, e.g. ("stop", "spp"); () the body as a whole."""
    return RequestValidationError([{"type": "value_error", "loc": ("body", *loc), "msg": message}])


async def request_validation_error(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, RequestValidationError)
    return JSONResponse(
        status_code=status.HTTP_422_UNPROCESSABLE_CONTENT,
        content={"detail": _json_safe(jsonable_encoder(exc.errors()))},
    )

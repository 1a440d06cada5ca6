"""Print the API's OpenAPI document: `python -m fiiray.service.openapi > docs/openapi.json`.

The committed docs/openapi.json is the contract for clients; a test fails when it drifts from
the app.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path
from typing import Any

from fiiray.service.app import create_app
from fiiray.service.settings import ServiceSettings


def openapi_document(public_read: bool = True) -> dict[str, Any]:
    """The document of a farm with default settings (the committed one), or with reads that
    need the token."""
    with tempfile.TemporaryDirectory() as folder:
        settings = ServiceSettings(
            data_dir=Path(folder), api_token="unused", public_read=public_read
        )
        # No connection is made: the document only needs the routes.
        return create_app(settings, "redis://127.0.0.1:1/0").openapi()


def main() -> None:
    json.dump(openapi_document(), sys.stdout, indent=2, sort_keys=True)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()

#!/usr/bin/env bash
# Sets up a virtual environment with fiiRay and its test dependencies, then runs lint and tests.
# Usage: scripts/test.sh [pytest arguments]
set -euo pipefail
cd "$(dirname "$0")/.."
venv=${FIIRAY_VENV:-.venv}
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet ".[test]"
"$venv/bin/ruff" check python tests bench
"$venv/bin/ruff" format --check python tests bench
exec "$venv/bin/python" -m pytest -q "$@"

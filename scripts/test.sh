#!/usr/bin/env bash
# Sets up a virtual environment with fiiRay and its test dependencies, then runs lint and tests.
# Usage: scripts/test.sh [pytest arguments]
set -euo pipefail
cd "$(dirname "$0")/.."
venv=${FIIRAY_VENV:-.venv}
source scripts/venv.sh
ensure_venv "$venv"
"$venv/bin/python" -m pip install --quiet ".[test]"
# The viewer's browser test drives Debian's Chromium.
if [ ! -x /usr/bin/chromium ] && command -v apt-get >/dev/null; then
  sudo=$([ "$(id -u)" = 0 ] || echo sudo)
  $sudo apt-get update -qq && $sudo apt-get install -y --no-install-recommends chromium >/dev/null
fi
"$venv/bin/ruff" check python service worker tests bench
"$venv/bin/ruff" format --check python service worker tests bench
exec "$venv/bin/python" -m pytest -q "$@"

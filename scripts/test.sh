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
# The Blender add-on's tests drive Blender as a Python module; bpy pins its own numpy, so it
# gets a virtual environment of its own (bpy 5.0.1 is built for CPython 3.11).
blender_venv=${FIIRAY_BLENDER_VENV:-.venv-blender}
[ -x "$blender_venv/bin/python" ] || python3.11 -m venv "$blender_venv"
"$blender_venv/bin/python" -m pip install --quiet bpy==5.0.1
export FIIRAY_BLENDER_PYTHON="$PWD/$blender_venv/bin/python"
"$venv/bin/ruff" check python service worker tests bench blender
"$venv/bin/ruff" format --check python service worker tests bench blender
exec "$venv/bin/python" -m pytest -q "$@"

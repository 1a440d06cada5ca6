#!/usr/bin/env bash
# Sets up a virtual environment with fiiRay and renders the Cornell box to cornell-box.png and
# cornell-box.exr in the current directory.
# Usage: scripts/quickstart.sh [extra arguments for `fiiray render`]
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
venv=${FIIRAY_VENV:-$repo/.venv}
source "$repo/scripts/venv.sh"
ensure_venv "$venv"
"$venv/bin/python" -m pip install --quiet "$repo"
scene="$repo/scenes/cornell-box/cornell-box.xml"
"$venv/bin/fiiray" info "$scene"
"$venv/bin/fiiray" render "$scene" -o cornell-box.png -o cornell-box.exr "$@"
echo "Wrote cornell-box.png and cornell-box.exr"

#!/usr/bin/env bash
# Sets up a virtual environment with fiiRay and starts the render farm on this machine: the API
# and viewer, the scheduler and merger, a Redis (started for it unless FIIRAY_REDIS_URL is set)
# and one worker using every core. Prints the viewer's URL and the API token.
# Usage: scripts/farm.sh [arguments for `fiiray serve`, e.g. --port 8080 --data /srv/fiiray]
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
venv=${FIIRAY_VENV:-$repo/.venv}
source "$repo/scripts/venv.sh"
ensure_venv "$venv"
"$venv/bin/python" -m pip install --quiet "$repo"
exec "$venv/bin/fiiray" serve "$@"

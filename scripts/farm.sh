#!/usr/bin/env bash
# Sets up a virtual environment with fiiRay and starts the render farm on this machine: the API
# and viewer, the scheduler and merger, a Redis (started for it unless FIIRAY_REDIS_URL is set)
# and one worker using every core. Prints the viewer's URL and the API token.
# fiiRay is (re)installed only when its sources changed since the last install from here.
# Usage: scripts/farm.sh [arguments for `fiiray serve`, e.g. --port 8080 --data /srv/fiiray]
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
venv=${FIIRAY_VENV:-$repo/.venv}
source "$repo/scripts/venv.sh"
stamp="$venv/.fiiray-sources"

# Every source file's path, size and modification time, hashed: what the install was made from.
sources_hash() {
  python3 - "$repo" <<'PY'
import hashlib, os, sys

root = sys.argv[1]
digest = hashlib.sha256()
for top in ("pyproject.toml", "native", "python", "service", "worker", "web"):
    path = os.path.join(root, top)
    files = [path] if os.path.isfile(path) else [
        os.path.join(folder, name)
        for folder, dirs, names in os.walk(path)
        if "__pycache__" not in folder
        for name in names
    ]
    for f in sorted(files):
        info = os.stat(f)
        digest.update(f"{os.path.relpath(f, root)} {info.st_size} {info.st_mtime_ns}\n".encode())
print(digest.hexdigest())
PY
}

now="$(sources_hash)"
if [ -x "$venv/bin/fiiray" ] && [ "$(cat "$stamp" 2>/dev/null)" = "$now" ]; then
  echo "farm.sh: fiiRay in $venv is up to date with $repo; not reinstalling"
else
  echo "farm.sh: installing fiiRay into $venv (first run, or its sources changed; compiling" \
    "the native core takes a few minutes) ..."
  ensure_venv "$venv"
  "$venv/bin/python" -m pip install --quiet "$repo[embedded-redis]"
  echo "$now" >"$stamp"
fi
echo "farm.sh: starting fiiray serve $*"
exec "$venv/bin/fiiray" serve "$@"

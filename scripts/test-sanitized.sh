#!/usr/bin/env bash
# Builds the native core with AddressSanitizer and UndefinedBehaviorSanitizer into its own
# virtual environment and runs the test suite against it (run before a release).
# Usage: scripts/test-sanitized.sh [pytest arguments]
set -euo pipefail
cd "$(dirname "$0")/.."
venv=.venv-sanitize
source scripts/venv.sh
ensure_venv "$venv"
FIIRAY_SANITIZE=ON "$venv/bin/python" -m pip install --quiet ".[test]" \
  -Cbuild-dir=build/sanitize -Ccmake.build-type=RelWithDebInfo
# Python itself is not instrumented, so the runtime is preloaded and leak checks (which would
# report the interpreter's own allocations) are off; any memory error or UB aborts the run.
export LD_PRELOAD="$(gcc -print-file-name=libasan.so):$(gcc -print-file-name=libubsan.so)"
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
exec "$venv/bin/python" -m pytest -q "$@"

# Sourced by the other scripts: `ensure_venv DIR` makes DIR a virtual environment with a
# current pip (created once, reused after).
ensure_venv() {
  [ -x "$1/bin/python" ] || python3 -m venv "$1"
  "$1/bin/python" -m pip install --quiet --upgrade pip
}

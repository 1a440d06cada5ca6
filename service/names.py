"""Names users give (job names, upload filenames) are printed in terminals and in the viewer, so
control characters are refused: an ANSI escape sequence could rewrite a terminal's screen, a
newline forge a log line."""

from __future__ import annotations

import unicodedata
from urllib.parse import quote


def _is_control(c: str) -> bool:
    # Unicode's Cc: C0 (NUL to US, ESC among them), DEL and C1 (CSI 0x9b among them).
    return unicodedata.category(c) == "Cc"


def _shown(value: str) -> str:
    # The name as a message can show it: control characters spelled out, nothing else changed.
    return "".join(f"\\x{ord(c):02x}" if _is_control(c) else c for c in value)


def control_character_problem(field: str, value: str) -> str | None:
    """Why `value` cannot be the name in `field`, or None if it can."""
    found = sorted({c for c in value if _is_control(c)})
    if not found:
        return None
    listed = ", ".join(_shown(c) for c in found)
    return (
        f"{field} '{_shown(value)}' contains control characters ({listed}): remove them; "
        "names are shown in terminals and the viewer"
    )


# Characters no common file system takes in a name, or that a shell or a download dialog reads
# as a path: replaced, so a job name is always a file name.
_NOT_IN_FILENAMES = frozenset('/\\:*?"<>|')


def file_name(name: str, extension: str) -> str:
    """A file name for a download of `name` (a job name): path and reserved characters
    replaced by "_", no leading dots (a hidden file, or ".."), never empty."""
    safe = "".join("_" if c in _NOT_IN_FILENAMES or _is_control(c) else c for c in name)
    return f"{safe.strip().lstrip('.') or 'image'}.{extension}"


def content_disposition(filename: str, disposition: str = "attachment") -> str:
    """A Content-Disposition naming `filename`: an ASCII fallback for old clients and the exact
    name in RFC 6266's filename*."""
    ascii_name = filename.encode("ascii", "replace").decode().replace("?", "_")
    return f"{disposition}; filename=\"{ascii_name}\"; filename*=UTF-8''{quote(filename, safe='')}"

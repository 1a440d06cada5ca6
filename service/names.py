"""Names users give (job names, upload filenames) are printed in terminals and in the viewer, so
control characters are refused: an ANSI escape sequence could rewrite a terminal's screen, a
newline forge a log line."""

from __future__ import annotations

import unicodedata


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

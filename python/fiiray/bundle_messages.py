"""Messages about a bundle as its sender sees it: paths relative to the bundle, no others.

Loaders and libraries name the files they open by their paths on the machine that loads them
(the service's staging folder, a worker's cache, a target resolved through ``/proc/self/cwd``).
The farm's users sent a bundle and know only its member names; the machine's folders are none
of their business. Used where the farm answers: the upload check and the workers' chunk errors.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

TOP_FOLDER = "the bundle's top folder"
OUTSIDE = "a path outside the bundle"

# An absolute POSIX path standing alone: not after a word character, '/', '.', ':' or '~'
# (so neither "and/or" nor a URL), up to a space, quote, bracket or punctuation after it.
_ABSOLUTE = re.compile(r"(?<![\w/.:~-])/[^\s'\"()\[\]{}<>,;:]+")
# The loaders quote a path written in the scene file ('...'): the sender's own text, kept. An
# apostrophe inside a word ("scene's") neither opens nor closes a quote.
_QUOTED = re.compile(r"(?<!\w)'[^'\n]*'(?!\w)")


def relative_to_bundle(message: str, root: Path) -> str:
    """`message` with paths inside `root` made relative to it, `root` itself named as the
    bundle's top folder, and any other absolute path (outside quotes) replaced."""
    forms = {str(root), os.path.abspath(root), str(Path(root).resolve())}
    for form in sorted(forms, key=len, reverse=True):  # the longest first: no partial match
        message = message.replace(form + os.sep, "")
        message = re.sub(re.escape(form) + r"(?![\w.-])", TOP_FOLDER, message)
    kept = [(m.start(), m.end()) for m in _QUOTED.finditer(message)]

    def replace(match: re.Match[str]) -> str:
        inside_quotes = any(a < match.start() < b for a, b in kept)
        return match.group(0) if inside_quotes else OUTSIDE

    return _ABSOLUTE.sub(replace, message)

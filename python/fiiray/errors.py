"""Errors raised for bad scene and mesh input.

Every problem in a file the user hands us ends as a :class:`SceneError`: one exception type to
catch, whose text says where the problem is (file, line or element) and how to fix it.
"""

from __future__ import annotations

import difflib
import os
from collections.abc import Iterable

__all__ = ["SceneError", "did_you_mean"]


def did_you_mean(value: str, choices: Iterable[str], *, form: str = "'{}'") -> str:
    """``"did you mean 'diffuse'? "`` for the choice closest to a misspelt ``value``, written
    as ``form`` says (``"<{}>"`` for elements), or nothing when none is close."""
    match = difflib.get_close_matches(value, list(choices), n=1, cutoff=0.6)
    return f"did you mean {form.format(match[0])}? " if match else ""


class SceneError(ValueError):
    """A scene or mesh file that cannot be loaded.

    Attributes:
        file: the file the problem is in, as the user named it (``None`` if not tied to one).
        location: where in the file, e.g. ``'line 12, <mat name="red">'`` or
            ``"bytes 32-127 (positions)"``; ``None`` when the whole file is at fault.
        message: what is wrong and the fix, without the file and location prefix.

    ``str(error)`` joins the three: ``"scenes/x.xml, line 12, <mat name="red">: unknown ..."``.
    It subclasses ValueError so callers that already catch bad values keep working.
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | os.PathLike[str] | None = None,
        location: str | None = None,
    ) -> None:
        # Only the message goes to args: the default pickling (cls(*args) then __dict__) then
        # rebuilds the exception exactly, which matters when workers send errors across processes.
        super().__init__(message)
        self.message = message
        self.file = os.fspath(file) if file is not None else None
        self.location = location

    def __str__(self) -> str:
        where = ", ".join(part for part in (self.file, self.location) if part)
        return f"{where}: {self.message}" if where else self.message

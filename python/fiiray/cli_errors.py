"""The command line's exit codes and the error it prints as one line; its own module so that the
commands (render, submit, jobs, serve, keys, worker) and `fiiray.cli`, which builds their parsers,
need not import each other.

Exit codes: 0 success, 1 failure while rendering or writing, 2 bad input (arguments, scene file,
output path), 130 interrupted by Ctrl-C.
"""

from __future__ import annotations

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


class CliError(Exception):
    """An error the user can fix; printed as one line without a traceback."""

    def __init__(self, message: str, code: int = EXIT_USAGE) -> None:
        super().__init__(message)
        self.code = code

"""Whitespace-separated numbers from text, parsed in C by numpy, with exact error positions."""

from __future__ import annotations

import re
import warnings

import numpy as np

__all__ = ["NumberTextError", "format_rows", "parse_floats", "parse_indices"]

# The separators numpy's parser skips (C isspace). str.split() and str.strip() also treat
# other characters as space (\x1c-\x1f, \x85, \xa0, ...), which numpy reads as part of a token:
# counting tokens with them made an error's token index point past the real tokens.
_C_SPACE = " \t\n\v\f\r"
_C_SPACE_RUN = re.compile(f"[{_C_SPACE}]+")


def _split(text: str) -> list[str]:
    return [token for token in _C_SPACE_RUN.split(text) if token]


class NumberTextError(ValueError):
    """A token that is not a number; ``token_index`` counts tokens from 0."""

    def __init__(self, token_index: int, token: str, what: str) -> None:
        super().__init__(f"value {token_index + 1} ({token!r}) is not {what}")
        self.token_index = token_index
        self.token = token


def parse_floats(text: str | bytes) -> np.ndarray:
    """All numbers in ``text`` as float64 (NaN and inf pass; callers check finiteness)."""
    if isinstance(text, bytes):
        text = text.decode("ascii", errors="replace")
    # np.fromstring returns a bogus [-1.] for whitespace-only input instead of [].
    if not text.strip(_C_SPACE):
        return np.empty(0, dtype=np.float64)
    try:
        with warnings.catch_warnings():
            # numpy < 2 only warns (and truncates) on a bad token; make that an error too.
            warnings.simplefilter("error", DeprecationWarning)
            return np.fromstring(text, dtype=np.float64, sep=" ")
    except (ValueError, DeprecationWarning):
        raise _locate(text, "a number") from None


def parse_indices(text: str | bytes) -> np.ndarray:
    """Whole numbers in ``text`` as int64.

    Parsed as floats (numpy's integer text parsing accepts '1 - 2' as [1, -2] and saturates on
    overflow), then required to be integral; float64 is exact for any index below 2^53.
    """
    values = parse_floats(text)
    whole = np.isfinite(values) & (values == np.floor(values)) & (np.abs(values) < 2**53)
    if not whole.all():
        bad = int(np.flatnonzero(~whole)[0])
        if isinstance(text, bytes):
            text = text.decode("ascii", errors="replace")
        raise NumberTextError(bad, _split(text)[bad], "a whole number")
    return values.astype(np.int64)


def _locate(text: str, what: str) -> NumberTextError:
    # Error path only: find the first token numpy itself refuses (Python's float() accepts more,
    # e.g. '1_000'), to name it in the message.
    tokens = _split(text)
    for index, token in enumerate(tokens):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", DeprecationWarning)
                np.fromstring(token, dtype=np.float64, sep=" ")
        except (ValueError, DeprecationWarning):
            return NumberTextError(index, token, what)
    return NumberTextError(0, tokens[0] if tokens else "", what)


def format_rows(array: np.ndarray, prefix: str = "") -> str:
    """One line per row, values separated by spaces, each line ending in a newline.

    numpy's str() of a float32 is the shortest text that reads back to the same float32
    ('0.5592', not '0.559199989'), so files stay readable and round-trip exactly.
    """
    if array.shape[0] == 0:
        return ""
    rows = map(" ".join, array.astype(str).tolist())  # C-level iteration, no Python loop body
    return prefix + f"\n{prefix}".join(rows) + "\n"

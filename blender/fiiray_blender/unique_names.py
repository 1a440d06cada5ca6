"""Names made unique within one kind (objects, materials, textures) by numbering repeats."""

from __future__ import annotations


class UniqueNames:
    def __init__(self, separator: str = ".") -> None:
        self._used: set[str] = set()
        self._separator = separator

    def __call__(self, name: str) -> str:
        """`name`, or `name` + separator + 2, 3, ... if it was given out already."""
        candidate, n = name, 1
        while candidate in self._used:
            n += 1
            candidate = f"{name}{self._separator}{n}"
        self._used.add(candidate)
        return candidate

"""Wavefront OBJ meshes, read with numpy over the file's bytes (no per-line Python loop).

Read: ``v x y z [w]`` (extra values such as vertex colours are ignored), ``vt u [v [w]]``,
``vn x y z`` and ``f`` with corners ``v``, ``v/vt``, ``v//vn`` or ``v/vt/vn``; indices count
from 1, negative ones count back from the last vertex defined before the face. Polygons are
fanned into triangles. Every other statement (o, g, s, usemtl, mtllib, l, p, ...) and ``#``
comments are ignored: the file becomes one mesh.

OBJ indexes positions, uvs and normals separately; the renderer wants one index per vertex, so
corners are de-indexed into unique (v, vt, vn) combinations, numbered in order of first use.
An attribute is kept only if every corner has one.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from fiiray.errors import SceneError
from fiiray.meshio.mesh_data import MeshData, check_mesh
from fiiray.meshio.numbers import NumberTextError, format_rows, parse_floats
from fiiray.meshio.polygons import fan_triangulate

__all__ = ["read_obj", "write_obj"]

_SPACE, _NEWLINE, _HASH, _SLASH = 32, 10, 35, 47


class _Tokens:
    """Whitespace-separated tokens of a byte buffer: starts, ends (exclusive) and lines."""

    def __init__(self, data: np.ndarray) -> None:
        self.data = data
        is_token = (data != _SPACE) & (data != _NEWLINE)
        edges = np.diff(is_token.view(np.int8), prepend=np.int8(0), append=np.int8(0))
        self.starts = np.flatnonzero(edges == 1)
        self.ends = np.flatnonzero(edges == -1)
        newlines = np.flatnonzero(data == _NEWLINE)
        # 0-based line of each token: the number of newlines before it.
        self.lines = np.searchsorted(newlines, self.starts)

    def gather(self, which: np.ndarray) -> bytes:
        """The selected tokens joined by single spaces."""
        starts, ends = self.starts[which], self.ends[which]
        lengths = ends - starts + 1  # the byte after a token is always a separator
        total = int(lengths.sum())
        shift = np.repeat(starts - (np.cumsum(lengths) - lengths), lengths)
        out = self.data[np.arange(total) + shift]
        out[out == _NEWLINE] = _SPACE
        return out.tobytes()

    def text(self, token: int) -> str:
        return bytes(self.data[self.starts[token] : self.ends[token]]).decode(errors="replace")


def read_obj(path: str | os.PathLike[str]) -> MeshData:
    """Read an OBJ file as one mesh named after the file (without extension)."""
    try:
        raw = Path(path).read_bytes()
    except OSError as error:
        raise SceneError(
            f"cannot read the file ({error.strerror or error}); check the path and permissions",
            file=path,
        ) from error
    return _Reader(path, raw).mesh()


class _Reader:
    def __init__(self, path: str | os.PathLike[str], raw: bytes) -> None:
        self.path = path
        if b"\n" not in raw and b"\r" in raw:  # classic Mac line ends
            raw = raw.replace(b"\r", b"\n")
        continuation = raw.find(b"\\\n")
        if continuation < 0:
            continuation = raw.find(b"\\\r\n")
        if continuation >= 0:
            raise self.error(
                raw.count(b"\n", 0, continuation),
                "a line ending in '\\' (line continuation) is not supported; join the lines",
            )
        data = np.frombuffer(raw + b"\n", dtype=np.uint8).copy()
        data[np.isin(data, (9, 11, 12, 13))] = _SPACE  # tab, VT, FF, CR are spaces here
        _blank_comments(data)
        self.tokens = tokens = _Tokens(data)
        # A line's first token is its keyword; the other tokens are its values.
        self.first = np.ones(tokens.starts.size, dtype=bool)
        self.first[1:] = tokens.lines[1:] != tokens.lines[:-1]
        self.statement_of = np.cumsum(self.first) - 1  # each token's statement (line) number
        self.keyword_tokens = np.flatnonzero(self.first)

    def error(self, line: int, message: str) -> SceneError:
        return SceneError(message, file=self.path, location=f"line {line + 1}")

    def mesh(self) -> MeshData:
        tokens = self.tokens
        data = tokens.data
        starts = tokens.starts[self.keyword_tokens]
        length = tokens.ends[self.keyword_tokens] - starts
        c0 = data[starts]
        c1 = data[np.minimum(starts + 1, data.size - 1)]
        kinds = {
            "v": (length == 1) & (c0 == ord("v")),
            "vt": (length == 2) & (c0 == ord("v")) & (c1 == ord("t")),
            "vn": (length == 2) & (c0 == ord("v")) & (c1 == ord("n")),
            "f": (length == 1) & (c0 == ord("f")),
        }
        positions = self.vectors(kinds["v"], least=3, width=3, keyword="v")
        uvs = self.vectors(kinds["vt"], least=1, width=2, keyword="vt")
        normals = self.vectors(kinds["vn"], least=3, width=3, keyword="vn")

        corner_tokens, sizes = self.values_of(kinds["f"])
        if sizes.size and sizes.min() < 3:
            bad = int(np.flatnonzero(sizes < 3)[0])
            raise self.error(
                self.statement_line(int(np.flatnonzero(kinds["f"])[bad])),
                f"the face has {int(sizes[bad])} vertices; a face needs at least 3",
            )
        v, vt, vn, vt_given, vn_given = self.corners(corner_tokens)
        face_of_corner = self.statement_of[corner_tokens]
        # How many of each were defined before each corner's face: negative indices count back.
        before = {kind: np.cumsum(kinds[kind])[face_of_corner] for kind in ("v", "vt", "vn")}
        columns = [self.resolve(v, before["v"], positions.shape[0], corner_tokens, "v")]
        has_vt = bool(vt_given.size) and bool(vt_given.all())
        has_vn = bool(vn_given.size) and bool(vn_given.all())
        if has_vt:
            columns.append(self.resolve(vt, before["vt"], uvs.shape[0], corner_tokens, "vt"))
        if has_vn:
            columns.append(self.resolve(vn, before["vn"], normals.shape[0], corner_tokens, "vn"))
        triangles = fan_triangulate(np.arange(v.size), sizes)

        name = Path(self.path).stem
        if all(np.array_equal(column, columns[0]) for column in columns[1:]) and all(
            array.shape[0] == positions.shape[0]
            for array, kept in ((uvs, has_vt), (normals, has_vn))
            if kept
        ):
            # Every corner uses the same number for v, vt and vn (as write_obj and many
            # exporters do): the file is already indexed per vertex, keep it as it is.
            mesh = MeshData(
                positions,
                columns[0][triangles],
                normals=normals if has_vn else None,
                uvs=uvs if has_vt else None,
                name=name,
            )
        else:
            unique, first_use, inverse = np.unique(
                np.column_stack(columns), axis=0, return_index=True, return_inverse=True
            )
            # np.unique sorts; renumber so vertices come in the order the faces first use them.
            order = np.argsort(first_use, kind="stable")
            rank = np.empty_like(order)
            rank[order] = np.arange(order.size)
            unique = unique[order]
            corner_vertex = rank[inverse.reshape(-1)]
            mesh = MeshData(
                positions[unique[:, 0]],
                corner_vertex[triangles],
                normals=normals[unique[:, -1]] if has_vn else None,
                uvs=uvs[unique[:, 1]] if has_vt else None,
                name=name,
            )
        check_mesh(mesh, self.path, None)
        return mesh

    def statement_line(self, statement: int) -> int:
        return int(self.tokens.lines[self.keyword_tokens[statement]])

    def values_of(self, kind: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Value tokens of the statements of one kind, and how many each statement has."""
        selected = np.flatnonzero(~self.first & kind[self.statement_of])
        counts = np.bincount(self.statement_of[selected], minlength=kind.size)[kind]
        return selected, counts

    def vectors(self, kind: np.ndarray, *, least: int, width: int, keyword: str) -> np.ndarray:
        """The first ``width`` numbers of each ``keyword`` statement (missing ones are 0)."""
        selected, counts = self.values_of(kind)
        if counts.size == 0:
            return np.empty((0, width), dtype=np.float32)
        if counts.min() < least:
            bad = int(np.flatnonzero(counts < least)[0])
            raise self.error(
                self.statement_line(int(np.flatnonzero(kind)[bad])),
                f"'{keyword}' needs at least {least} numbers, found {int(counts[bad])}",
            )
        numbers = self.numbers(selected, "a number")
        offsets = np.cumsum(counts) - counts
        column = np.arange(width)
        take = offsets[:, None] + np.minimum(column, counts[:, None] - 1)
        vectors = np.where(column < counts[:, None], numbers[take], 0.0).astype(np.float32)
        bad = ~np.isfinite(vectors).all(axis=1)
        if bad.any():
            row = int(np.flatnonzero(bad)[0])
            raise self.error(
                self.statement_line(int(np.flatnonzero(kind)[row])),
                f"'{keyword}' {tuple(float(x) for x in vectors[row])} is NaN or infinite "
                f"(bad lines: {int(bad.sum())}); fix the program that wrote the file",
            )
        return vectors

    def numbers(self, selected: np.ndarray, what: str) -> np.ndarray:
        try:
            numbers = parse_floats(self.tokens.gather(selected))
        except NumberTextError as error:
            token = int(selected[error.token_index])
            raise self.error(
                int(self.tokens.lines[token]),
                f"{self.tokens.text(token)!r} is not {what}",
            ) from None
        return numbers

    def corners(self, corner_tokens: np.ndarray) -> tuple[np.ndarray, ...]:
        """(v, vt, vn, vt given, vn given) for each face corner, indices as written."""
        tokens = self.tokens
        data = tokens.data
        if corner_tokens.size == 0:
            empty = np.empty(0, dtype=np.int64)
            return empty, empty, empty, empty.astype(bool), empty.astype(bool)
        slashes = np.flatnonzero(data == _SLASH)
        slash_token = np.searchsorted(tokens.starts, slashes, side="right") - 1
        slash_count = np.bincount(slash_token, minlength=tokens.starts.size)[corner_tokens]
        double = data[slashes + 1] == _SLASH
        double_count = np.bincount(slash_token[double], minlength=tokens.starts.size)[corner_tokens]
        starts, ends = tokens.starts[corner_tokens], tokens.ends[corner_tokens]
        malformed = (
            (slash_count > 2)
            | (double_count > 1)
            | (data[starts] == _SLASH)
            | (data[ends - 1] == _SLASH)
        )
        if malformed.any():
            token = int(corner_tokens[np.flatnonzero(malformed)[0]])
            raise self.error(
                int(tokens.lines[token]),
                f"face corner {tokens.text(token)!r} is not v, v/vt, v//vn or v/vt/vn",
            )
        gathered = np.frombuffer(tokens.gather(corner_tokens), dtype=np.uint8).copy()
        gathered[gathered == _SLASH] = _SPACE
        try:
            numbers = parse_floats(gathered.tobytes())
        except NumberTextError:
            numbers = np.empty(0)
        per_corner = slash_count + 1 - double_count
        whole = numbers.size == int(per_corner.sum()) and bool((numbers == np.floor(numbers)).all())
        if not whole:
            self.bad_corner(corner_tokens)
        numbers = numbers.astype(np.int64)
        offsets = np.cumsum(per_corner) - per_corner
        v = numbers[offsets]
        vt_given = (slash_count >= 1) & (double_count == 0)
        vn_given = slash_count == 2
        vt = numbers[np.minimum(offsets + 1, numbers.size - 1)]
        vn = numbers[offsets + per_corner - 1]
        return v, vt, vn, vt_given, vn_given

    def bad_corner(self, corner_tokens: np.ndarray) -> None:
        # Error path only: find the corner whose fields are not whole numbers.
        for token in corner_tokens:
            for part in self.tokens.text(int(token)).split("/"):
                try:
                    int(part or "1")
                except ValueError:
                    raise self.error(
                        int(self.tokens.lines[token]),
                        f"face corner {self.tokens.text(int(token))!r} has {part!r}, not a "
                        "whole number",
                    ) from None
        raise self.error(0, "face indices could not be read")  # unreachable in practice

    def resolve(
        self,
        index: np.ndarray,
        defined_before: np.ndarray,
        total: int,
        corner_tokens: np.ndarray,
        keyword: str,
    ) -> np.ndarray:
        """1-based and negative OBJ indices to 0-based ones, each checked against ``total``."""
        resolved = np.where(index < 0, defined_before + index, index - 1)
        bad = (index == 0) | (resolved < 0) | (resolved >= total)
        if bad.any():
            corner = int(np.flatnonzero(bad)[0])
            token = int(corner_tokens[corner])
            value = int(index[corner])
            if value == 0:
                reason = "index 0 is not valid: OBJ indices count from 1"
            else:
                reason = (
                    f"index {value} refers to no '{keyword}' line: the file has {total} "
                    f"({int(defined_before[corner])} before this face)"
                )
            raise self.error(
                int(self.tokens.lines[token]),
                f"face corner {self.tokens.text(token)!r}: {reason}",
            )
        return resolved


def _blank_comments(data: np.ndarray) -> None:
    """Overwrite everything from a '#' to the end of its line with spaces, in place."""
    hashes = np.flatnonzero(data == _HASH)
    if hashes.size == 0:
        return
    newlines = np.flatnonzero(data == _NEWLINE)
    line_end = newlines[np.searchsorted(newlines, hashes)]
    # Only the first '#' of a line matters; the ranges are then disjoint.
    line_end, first = np.unique(line_end, return_index=True)
    start = hashes[first]
    mark = np.zeros(data.size + 1, dtype=np.int8)
    mark[start] += 1
    mark[line_end] -= 1
    data[np.cumsum(mark[:-1], dtype=np.int8) > 0] = _SPACE


def write_obj(path: str | os.PathLike[str], mesh: MeshData) -> None:
    """Write ``mesh`` as OBJ: v, vt, vn and triangles whose corners share one index (i/i/i)."""
    parts = [f"# {mesh.name or 'mesh'}, written by fiiray\n"]
    for keyword, array in (("v", mesh.positions), ("vt", mesh.uvs), ("vn", mesh.normals)):
        if array is not None:
            parts.append(format_rows(array, f"{keyword} "))
    index = (mesh.indices.astype(np.int64) + 1).astype(str)
    fields, separator = {
        (True, True): (3, "/"),
        (True, False): (2, "/"),
        (False, True): (2, "//"),
        (False, False): (1, ""),
    }[(mesh.uvs is not None, mesh.normals is not None)]
    corner = index
    for _ in range(fields - 1):
        corner = np.char.add(np.char.add(corner, separator), index)
    parts.append(format_rows(corner, "f "))
    Path(path).write_text("".join(parts), encoding="utf-8")

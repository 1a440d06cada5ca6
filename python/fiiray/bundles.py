"""Unpack untrusted scene bundles (.zip, .tar.gz/.tgz, .tar, or a lone scene .xml) safely.

The farm's service and workers unpack what users upload, so every archive is treated as hostile:
member names are checked before anything is written (no absolute paths, ``..``, links, devices or
duplicates), bytes are counted as they are written rather than taken from headers, and files are
created through directory file descriptors with ``O_NOFOLLOW | O_EXCL`` so nothing can be written
outside the destination. Every problem is a :class:`BundleError` carrying the HTTP status the
service answers with; on any error the destination is left empty.
"""

from __future__ import annotations

import errno
import gzip
import lzma
import os
import re
import shutil
import stat
import struct
import tarfile
import unicodedata
import zipfile
import zlib
from collections.abc import Callable
from contextlib import nullcontext
from dataclasses import dataclass, field
from pathlib import Path, PureWindowsPath
from typing import IO, TypeVar
from xml.etree.ElementTree import ParseError

from defusedxml import DefusedXmlException
from defusedxml.ElementTree import iterparse

__all__ = [
    "HEAD_BYTES",
    "BundleError",
    "BundleLimits",
    "bundle_kind",
    "unpack_bundle",
]

HEAD_BYTES = 512  # how much of the upload bundle_kind needs to see (tar's magic is at 257)

_CHUNK = 1024 * 1024
_MAX_NAME_CHARS = 1024
_MAX_DEPTH = 32  # real scene folders are a few levels deep; this bounds the work per member
# Tar headers and padding are read but not written. A real archive has a few KiB of them per
# member, but a pax or long-name header can claim any size and tarfile reads it into memory.
_MAX_TAR_OVERHEAD = 64 * 1024 * 1024
_ACCEPTED = "a .zip, .tar.gz (.tgz) or .tar of the scene folder, or the scene's .xml file"
_CREATE_HINTS = {
    "zip": "with `cd scene-folder && zip -r ../scene.zip .`",
    "tar.gz": "with `tar -czf scene.tar.gz scene-folder`",
    "tar": "with `tar -cf scene.tar scene-folder`",
    "xml": "by saving the scene file again",
}
_LABELS = {"zip": "zip archive", "tar.gz": ".tar.gz archive", "tar": "tar archive", "xml": "upload"}
_EXTENSION_KINDS = {
    ".zip": "zip",
    ".tar.gz": "tar.gz",
    ".tgz": "tar.gz",
    ".tar": "tar",
    ".xml": "xml",
}
# What zipfile, tarfile, gzip and the decompressors raise on damaged or crafted input.
_ARCHIVE_ERRORS = (
    zipfile.BadZipFile,
    tarfile.TarError,
    EOFError,
    OSError,
    ValueError,
    NotImplementedError,
    OverflowError,
    struct.error,
    zlib.error,
    lzma.LZMAError,
)
_T = TypeVar("_T")


@dataclass(frozen=True)
class BundleLimits:
    """What an upload may unpack to; the service fills these from its settings."""

    max_unpacked_bytes: int = 2 * 1024**3  # total bytes written when unpacking
    max_files: int = 10_000  # members, files and folders alike
    # Unpacked bytes / archive bytes beyond which the bundle is a bomb. Checked only once more
    # than ratio_checked_above bytes are unpacked, so small, highly compressible meshes pass.
    max_ratio: float = 200.0
    ratio_checked_above: int = 64 * 1024**2


class BundleError(ValueError):
    """A bundle that cannot be accepted.

    Attributes:
        message: what is wrong and the fix.
        status: the HTTP status the service answers with (415 wrong type, 413 too large, 422
            otherwise).
        bundle: the bundle's file name as uploaded.
        member: the offending member, if the problem is tied to one.

    ``str(error)`` is ``"scene bundle 'x.zip', member '../a': <message>"``.
    """

    def __init__(
        self,
        message: str,
        *,
        status: int = 422,
        bundle: str | None = None,
        member: str | None = None,
    ) -> None:
        # Only the message goes to args, so default pickling rebuilds the error (as SceneError).
        super().__init__(message)
        self.message = message
        self.status = status
        self.bundle = bundle
        self.member = member

    def __str__(self) -> str:
        where = f"scene bundle {self.bundle!r}" if self.bundle is not None else "scene bundle"
        if self.member is not None:
            where += f", member {self.member!r}"
        return f"{where}: {self.message}"


def bundle_kind(data_head: bytes, filename: str) -> str:
    """``'zip'``, ``'tar'``, ``'tar.gz'`` or ``'xml'``, from the upload's first HEAD_BYTES bytes.

    The content decides; the file name only makes the error clearer when it promises a kind
    the content is not.
    """
    if data_head.startswith(b"PK\x03\x04"):
        return "zip"
    if data_head.startswith(b"\x1f\x8b"):
        return "tar.gz"
    if data_head[257:262] == b"ustar":
        return "tar"
    if _looks_like_xml(data_head):
        return "xml"
    if not data_head:
        problem = "the upload is empty"
    else:
        lower = filename.lower()
        named = next((k for ext, k in _EXTENSION_KINDS.items() if lower.endswith(ext)), None)
        problem = f"its content (starting {data_head[:8]!r}) is none of these"
        if named is not None:
            problem = (
                f"its name says {named} but its content (starting {data_head[:8]!r}) is not: "
                "it was renamed or is damaged"
            )
    raise BundleError(
        f"not a scene bundle: {problem}; upload {_ACCEPTED}", status=415, bundle=filename
    )


def _looks_like_xml(head: bytes) -> bool:
    """'<' after an optional byte order mark and whitespace (covers '<?xml' too)."""
    if head.startswith((b"\xff\xfe", b"\xfe\xff")):  # UTF-16, which expat reads too
        text = head[2:].decode("utf-16-le" if head[0] == 0xFF else "utf-16-be", "ignore")
        return text.lstrip().startswith("<")
    return head.removeprefix(b"\xef\xbb\xbf").lstrip().startswith(b"<")


def unpack_bundle(
    archive: Path,
    dest: Path,
    *,
    filename: str | None = None,
    limits: BundleLimits = BundleLimits(),
) -> Path:
    """Unpack ``archive`` (the upload, saved on disk) into the new or empty folder ``dest``.

    ``filename`` is the name the user uploaded it as (default: the archive's own name); it is
    used in messages and, for a lone XML file, as the file's name. Returns the path of the one
    scene file (root element ``<scene>``) inside ``dest``. Any problem with the upload raises
    BundleError and leaves ``dest`` as it was (absent, or empty).
    """
    bundle = filename if filename is not None else archive.name
    created = _prepare(dest)
    try:
        with archive.open("rb") as file:
            kind = bundle_kind(file.read(HEAD_BYTES), bundle)
        root_fd = os.open(dest, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW | os.O_CLOEXEC)
        try:
            unpacker = _Unpacker(root_fd, bundle, kind, limits, archive.stat().st_size)
            if kind == "xml":
                unpacker.copy_xml(archive)
            elif kind == "zip":
                unpacker.unpack_zip(archive)
            else:
                unpacker.unpack_tar(archive, compressed=kind == "tar.gz")
        finally:
            os.close(root_fd)
        return unpacker.find_scene(dest)
    except BaseException:
        _empty(dest, remove=created)
        raise


def _prepare(dest: Path) -> bool:
    """Create ``dest`` (True) or check that it is an empty real folder (False)."""
    if not os.path.lexists(dest):
        dest.mkdir(parents=True)
        dest.chmod(0o755)
        return True
    if dest.is_symlink() or not dest.is_dir() or any(dest.iterdir()):
        raise ValueError(f"unpack_bundle needs a new or empty folder, not {dest}")
    return False


def _empty(dest: Path, *, remove: bool) -> None:
    """Remove what unpacking wrote (rmtree does not follow symlinks)."""
    if remove:
        shutil.rmtree(dest, ignore_errors=True)
        return
    with os.scandir(dest) as entries:
        for entry in entries:
            if entry.is_dir(follow_symlinks=False):
                shutil.rmtree(entry.path, ignore_errors=True)
            else:
                os.unlink(entry.path)


@dataclass
class _Unpacker:
    """Checks members, writes them below ``root_fd`` and keeps the running totals."""

    root_fd: int
    bundle: str
    kind: str
    limits: BundleLimits
    archive_size: int
    members: int = 0
    written: int = 0
    files: set[tuple[str, ...]] = field(default_factory=set)
    dirs: set[tuple[str, ...]] = field(default_factory=set)

    # ---- errors ------------------------------------------------------------------------

    def error(self, message: str, member: str | None = None, status: int = 422) -> BundleError:
        return BundleError(message, status=status, bundle=self.bundle, member=member)

    def reading(self, call: Callable[..., _T], *args: object, member: str | None = None) -> _T:
        """``call(*args)`` on archive data, turning the library's errors into a clear 422."""
        try:
            return call(*args)
        except BundleError:
            raise
        except _ARCHIVE_ERRORS as error:
            raise self.error(
                f"the {_LABELS[self.kind]} is damaged or truncated "
                f"({type(error).__name__}: {error}); upload it again, or re-create it, e.g. "
                f"{_CREATE_HINTS[self.kind]}",
                member,
            ) from error

    # ---- limits ------------------------------------------------------------------------

    def count_member(self, member: str) -> None:
        self.members += 1
        if self.members > self.limits.max_files:
            limit = self.limits.max_files
            raise self.error(
                f"the bundle has more than {limit:,} members (files and folders), the farm's "
                f"limit (FIIRAY_MAX_BUNDLE_FILES={limit}); bundle only the scene file and the "
                "meshes it uses, or ask the farm's operator to raise FIIRAY_MAX_BUNDLE_FILES",
                member,
                413,
            )

    def too_large(self, member: str) -> BundleError:
        limit = self.limits.max_unpacked_bytes
        return self.error(
            f"the bundle unpacks to more than {limit:,} bytes, the farm's limit "
            f"(FIIRAY_MAX_UNPACKED_BYTES={limit}; a zip bomb?); leave renders and unused meshes "
            "out of the bundle, or ask the farm's operator to raise FIIRAY_MAX_UNPACKED_BYTES",
            member,
            413,
        )

    def add_bytes(self, count: int, member: str) -> None:
        self.written += count
        if self.written > self.limits.max_unpacked_bytes:
            raise self.too_large(member)
        limits = self.limits
        if (
            self.written > limits.ratio_checked_above
            and self.written > limits.max_ratio * self.archive_size
        ):
            raise self.error(
                f"the bundle unpacks to more than {limits.max_ratio:g} times its size "
                f"({self.written:,} bytes from {self.archive_size:,} so far), which is how a zip "
                "bomb looks; real scene files compress far less: re-create the archive from the "
                "scene folder, or ask the farm's operator to raise the ratio limit",
                member,
                413,
            )

    # ---- member names ------------------------------------------------------------------

    def claim(self, name: str, *, is_dir: bool) -> tuple[str, ...]:
        """Check a member's name and that no other member has it; return its path components."""
        if len(name) > _MAX_NAME_CHARS:
            raise self.error(
                f"the name is longer than {_MAX_NAME_CHARS} characters; shorten it", name
            )
        if any(unicodedata.category(c) in ("Cc", "Cs") for c in name):
            raise self.error(
                "the name contains a control character, NUL or bytes that are not UTF-8; "
                "rename the file to plain characters and re-create the archive",
                name,
            )
        path = name.replace("\\", "/")  # Windows tools write backslashes as separators
        if path.startswith("/") or re.match(r"[A-Za-z]:", path):
            raise self.error(
                "the path is absolute; archive the scene folder with paths relative to it, "
                f"e.g. {_CREATE_HINTS[self.kind]}",
                name,
            )
        parts = tuple(part for part in path.split("/") if part not in ("", "."))
        if ".." in parts:
            raise self.error(
                "the path contains '..' and could point out of the bundle's folder; archive the "
                f"scene folder with plain relative paths, e.g. {_CREATE_HINTS[self.kind]}",
                name,
            )
        if len(parts) > _MAX_DEPTH:
            raise self.error(
                f"the path is more than {_MAX_DEPTH} folders deep; flatten the scene folder", name
            )
        if not parts and not is_dir:
            raise self.error("the file has an empty name; remove it from the archive", name)
        for depth in range(1, len(parts)):
            if parts[:depth] in self.files:
                raise self.error(
                    f"'{'/'.join(parts[:depth])}' is both a file and a folder in the bundle; "
                    "rename one of them",
                    name,
                )
        if parts in self.files or (not is_dir and parts in self.dirs):
            raise self.error(
                "the bundle has two members by this name (e.g. from adding to an existing "
                "archive); keep one and re-create the archive",
                name,
            )
        (self.dirs if is_dir else self.files).add(parts)
        self.dirs.update(parts[:depth] for depth in range(1, len(parts)))
        return parts

    def refuse_type(self, name: str, what: str) -> BundleError:
        return self.error(
            f"the member is a {what}; bundles may hold only regular files and folders (a link "
            "could reach files outside the bundle): replace it by a copy of the file it points "
            "to, or leave it out",
            name,
        )

    # ---- writing -----------------------------------------------------------------------

    def make_dirs(self, parts: tuple[str, ...], member: str) -> int:
        """Open (creating as needed) the folder ``parts``, never following a symlink."""
        fd = self.root_fd
        try:
            for part in parts:
                try:
                    os.mkdir(part, 0o755, dir_fd=fd)
                    created = True
                except FileExistsError:
                    created = False
                flags = os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW | os.O_CLOEXEC
                child = os.open(part, flags, dir_fd=fd)
                if fd != self.root_fd:
                    os.close(fd)
                fd = child
                if created:
                    os.fchmod(fd, 0o755)  # mkdir's mode is masked by the umask
        except OSError as error:
            if fd != self.root_fd:
                os.close(fd)
            self.refuse_name(error, member)
            raise
        return fd

    def write_file(self, parts: tuple[str, ...], source: IO[bytes], member: str) -> None:
        """Stream ``source`` into a new file ``parts``, counting bytes against the limits."""
        dir_fd = self.make_dirs(parts[:-1], member)
        try:
            flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC
            fd = os.open(parts[-1], flags, 0o644, dir_fd=dir_fd)
        except OSError as error:
            self.refuse_name(error, member)
            raise
        finally:
            if dir_fd != self.root_fd:
                os.close(dir_fd)
        with os.fdopen(fd, "wb") as out:
            os.fchmod(fd, 0o644)
            while chunk := self.reading(source.read, _CHUNK, member=member):
                self.add_bytes(len(chunk), member)
                out.write(chunk)

    def refuse_name(self, error: OSError, member: str) -> None:
        """A name the file system refuses is the bundle's fault (422); other errors are ours."""
        if error.errno == errno.ENAMETOOLONG:
            raise self.error(
                "a part of the name is too long for the file system; shorten it", member
            )
        if error.errno in (errno.EEXIST, errno.ENOTDIR, errno.EISDIR, errno.ELOOP):
            raise self.error(
                "the member collides with another one (names that differ only in letter case, "
                "or a file where a folder should be); rename one of them",
                member,
            )

    # ---- the kinds ---------------------------------------------------------------------

    def copy_xml(self, archive: Path) -> None:
        name = _safe_xml_name(self.bundle)
        self.count_member(name)
        self.files.add((name,))
        with archive.open("rb") as source:
            self.write_file((name,), source, name)

    def unpack_zip(self, archive: Path) -> None:
        with archive.open("rb") as raw, self.reading(zipfile.ZipFile, raw) as zf:
            infos = zf.infolist()
            # Check every member before writing anything: the central directory has them all.
            planned = []
            for info in infos:
                name = info.orig_filename  # .filename is cut at a NUL, which we refuse instead
                self.count_member(name)
                mode = info.external_attr >> 16
                if stat.S_ISLNK(mode):
                    raise self.refuse_type(name, "symbolic link")
                if stat.S_IFMT(mode) not in (0, stat.S_IFREG, stat.S_IFDIR):
                    raise self.refuse_type(name, "device, fifo or socket")
                is_dir = name.replace("\\", "/").endswith("/") or stat.S_ISDIR(mode)
                if info.flag_bits & 0x1 and not is_dir:
                    raise self.error(
                        "the member is encrypted; re-create the archive without a password", name
                    )
                planned.append((info, self.claim(name, is_dir=is_dir), is_dir))
            # Fail early on honest sizes; the bytes are still counted as they are written.
            if sum(info.file_size for info in infos) > self.limits.max_unpacked_bytes:
                raise self.too_large(max(infos, key=lambda info: info.file_size).orig_filename)
            for info, parts, is_dir in planned:
                if is_dir:
                    if parts:
                        os.close(self.make_dirs(parts, info.orig_filename))
                    continue
                with self.reading(zf.open, info, member=info.orig_filename) as source:
                    self.write_file(parts, source, info.orig_filename)

    def unpack_tar(self, archive: Path, *, compressed: bool) -> None:
        # Stream mode reads the archive once, front to back (random access into a gzip stream
        # decompresses it again for every backward seek).
        with (
            archive.open("rb") as raw,
            gzip.GzipFile(fileobj=raw, mode="rb") if compressed else nullcontext(raw) as data,
            self.reading(tarfile.open, None, "r|", _TarStream(data, self)) as tar,
        ):
            members = iter(tar)
            while (member := self.reading(next, members, None)) is not None:
                self.unpack_tar_member(tar, member)

    def unpack_tar_member(self, tar: tarfile.TarFile, member: tarfile.TarInfo) -> None:
        name = member.name
        self.count_member(name)
        if member.issym():
            raise self.refuse_type(name, f"symbolic link (to {member.linkname!r})")
        if member.islnk():
            raise self.refuse_type(name, f"hard link (to {member.linkname!r})")
        if member.ischr() or member.isblk() or member.isfifo():
            raise self.refuse_type(name, "device or fifo")
        if not (member.isreg() or member.isdir()):
            raise self.refuse_type(name, f"tar member of type {member.type!r}")
        parts = self.claim(name, is_dir=member.isdir())
        if member.isdir():
            if parts:
                os.close(self.make_dirs(parts, name))
            return
        source = self.reading(tar.extractfile, member, member=name)
        assert source is not None  # extractfile returns None only for non-regular members
        with source:
            self.write_file(parts, source, name)

    # ---- the scene file ----------------------------------------------------------------

    def find_scene(self, dest: Path) -> Path:
        """The one written .xml file whose root element is <scene>."""
        scenes: list[str] = []
        others: list[tuple[str, str]] = []  # (file, why it is not a scene file)
        for parts in sorted(self.files):
            if not parts[-1].lower().endswith(".xml"):
                continue
            shown = "/".join(parts)
            try:
                tag = _root_tag(dest.joinpath(*parts))
            except (ParseError, DefusedXmlException, LookupError, ValueError) as error:
                others.append((shown, f"is not readable XML ({error})"))
                continue
            if tag == "scene":
                scenes.append(shown)
            else:
                others.append((shown, f"has the root element <{tag}>"))
        if len(scenes) == 1:
            return dest / scenes[0]
        if scenes:
            raise self.error(
                f"{len(scenes)} scene files (root element <scene>): {_listing(scenes)}; keep one "
                "(the farm renders one scene per bundle) and move the others out of the folder"
            )
        if self.kind == "xml":
            name, problem = others[0]
            raise self.error(
                f"not a scene file: it {problem}, and a scene file is XML with the root element "
                "<scene>; upload the scene file itself, or a .zip or .tar.gz of the scene folder "
                "with the scene file and its meshes",
                name,
            )
        listed = [f"{name} {problem}" for name, problem in others]
        found = f" (found: {_listing(listed)})" if others else ""
        raise self.error(
            f"no scene file: the bundle needs one XML file whose root element is <scene>{found}; "
            "add the scene file to the archive"
        )


class _TarStream:
    """The decompressed tar stream, refusing one that is mostly headers rather than file data."""

    def __init__(self, data: IO[bytes], unpacker: _Unpacker) -> None:
        self.data = data
        self.unpacker = unpacker
        self.total = 0

    def read(self, size: int = -1) -> bytes:
        chunk = self.data.read(size)
        self.total += len(chunk)
        if self.total - self.unpacker.written > _MAX_TAR_OVERHEAD + 2 * _CHUNK:
            raise self.unpacker.error(
                f"the tar stream has more than {_MAX_TAR_OVERHEAD // 1024**2} MiB of headers "
                "(a crafted archive?); re-create it, e.g. "
                f"{_CREATE_HINTS[self.unpacker.kind]}"
            )
        return chunk


def _root_tag(path: Path) -> str:
    """The root element's tag, read with defusedxml (no entities, no external references)."""
    with path.open("rb") as file:
        return next(iterparse(file, events=("start",)))[1].tag


def _listing(items: list[str], most: int = 10) -> str:
    shown = ", ".join(items[:most])
    return shown + (f" and {len(items) - most} more" if len(items) > most else "")


def _safe_xml_name(filename: str) -> str:
    """The uploaded name's last component in plain characters, or scene.xml."""
    name = re.sub(r"[^A-Za-z0-9_.-]", "_", PureWindowsPath(filename).name)  # splits on / and \
    if re.fullmatch(r"[A-Za-z0-9_-][A-Za-z0-9_.-]{0,95}\.xml", name, re.IGNORECASE):
        return name
    return "scene.xml"

"""Scene bundles: safe unpacking of untrusted .zip / .tar(.gz) / .xml uploads."""

from __future__ import annotations

import gzip
import io
import pickle
import stat
import tarfile
import warnings
import zipfile
from pathlib import Path

import pytest

import fiiray
import fiiray.bundles
from fiiray.bundles import BundleError, BundleLimits, bundle_kind, unpack_bundle

CORNELL = Path(__file__).resolve().parents[1] / "scenes" / "cornell-box"
SCENE_XML = b"""<?xml version="1.0" encoding="utf-8"?>
<scene version="2">
  <camera>
    <type>pinhole</type>
    <pos x="0" y="-5" z="1"/><lookAt x="0" y="0" z="0"/><up x="0" y="0" z="1"/>
    <angle>40</angle>
  </camera>
</scene>
"""
MESHES_XML = b'<?xml version="1.0"?>\n<meshes></meshes>\n'


# ---------------------------------------------------------------------------------- helpers


def make_zip(path: Path, members: list[tuple[str | zipfile.ZipInfo, bytes]]) -> Path:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # zipfile warns about duplicate names
        with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
            for info, data in members:
                zf.writestr(info, data)
    return path


def tar_member(name: str, data: bytes = b"", kind: bytes = tarfile.REGTYPE, **attrs) -> tuple:
    info = tarfile.TarInfo(name)
    info.type = kind
    info.size = len(data) if kind == tarfile.REGTYPE else 0
    for key, value in attrs.items():
        setattr(info, key, value)
    return info, data


def make_tar(path: Path, members: list[tuple], *, compressed: bool = True) -> Path:
    with tarfile.open(path, "w:gz" if compressed else "w") as tar:
        for info, data in members:
            tar.addfile(info, io.BytesIO(data) if info.isreg() else None)
    return path


def cornell_files() -> list[tuple[str, bytes]]:
    return [(p.name, p.read_bytes()) for p in sorted(CORNELL.iterdir())]


def unpack_error(archive: Path, dest: Path, **kwargs) -> BundleError:
    """The BundleError unpacking raises, after checking nothing was left in or beside dest."""
    before = set(archive.parent.iterdir())
    with pytest.raises(BundleError) as caught:
        unpack_bundle(archive, dest, **kwargs)
    assert not dest.exists() or not any(dest.iterdir())
    assert set(archive.parent.iterdir()) <= before | {dest}
    assert archive.name in str(caught.value) or "filename" in kwargs
    return caught.value


def check_member_error(error: BundleError, member: str, *words: str, status: int = 422) -> None:
    assert error.status == status
    assert error.member == member
    text = str(error)
    assert repr(member) in text, text
    for word in words:
        assert word in text, text


@pytest.fixture
def dest(tmp_path: Path) -> Path:
    return tmp_path / "out"


# ------------------------------------------------------------------------------ good bundles


def test_zip_of_scene_folder_unpacks_intact(tmp_path: Path, dest: Path) -> None:
    archive = make_zip(tmp_path / "bundle.zip", [("./", b""), *cornell_files()])
    scene = unpack_bundle(archive, dest)
    assert scene == dest / "cornell-box.xml"
    for name, data in cornell_files():
        assert (dest / name).read_bytes() == data
        assert stat.S_IMODE((dest / name).stat().st_mode) == 0o644
    assert fiiray.load_scene(scene).load_seconds >= 0


@pytest.mark.parametrize("compressed", [True, False])
def test_tar_with_a_top_level_folder(tmp_path: Path, dest: Path, compressed: bool) -> None:
    archive = tmp_path / ("bundle.tgz" if compressed else "bundle.tar")
    with tarfile.open(archive, "w:gz" if compressed else "w") as tar:
        tar.add(CORNELL, arcname="./cornell-box")
    scene = unpack_bundle(archive, dest)
    assert scene == dest / "cornell-box" / "cornell-box.xml"
    assert stat.S_IMODE((dest / "cornell-box").stat().st_mode) == 0o755
    fiiray.load_scene(scene)


def test_zip_with_folders_and_backslashes(tmp_path: Path, dest: Path) -> None:
    mesh = (CORNELL / "cornell-box.msh").read_bytes()
    scene_text = (CORNELL / "cornell-box.xml").read_bytes().replace(b"cornell-box.msh", b"m/c.msh")
    archive = make_zip(
        tmp_path / "bundle.zip", [("s/", b""), ("s\\m\\c.msh", mesh), ("s/scene.xml", scene_text)]
    )
    scene = unpack_bundle(archive, dest, filename="upload.zip")
    assert scene == dest / "s" / "scene.xml"
    assert (dest / "s" / "m" / "c.msh").read_bytes() == mesh
    fiiray.load_scene(scene)


def test_single_xml_file(tmp_path: Path, dest: Path) -> None:
    upload = tmp_path / "upload.bin"
    upload.write_bytes(b"\xef\xbb\xbf" + SCENE_XML)
    scene = unpack_bundle(upload, dest, filename="../../My Scene.xml")
    assert scene == dest / "My_Scene.xml"
    assert scene.read_bytes() == upload.read_bytes()
    assert fiiray.scene_loader.parse_scene(scene).camera is not None
    assert unpack_bundle(upload, tmp_path / "other").name == "scene.xml"  # .bin is no xml name


def test_single_xml_that_is_not_a_scene(tmp_path: Path, dest: Path) -> None:
    upload = tmp_path / "c.msh.xml"
    upload.write_bytes(MESHES_XML)
    error = unpack_error(upload, dest)
    check_member_error(error, "c.msh.xml", "root element <meshes>", "root element <scene>")


def test_existing_empty_dest_is_used_and_left_empty_on_error(tmp_path: Path, dest: Path) -> None:
    dest.mkdir()
    archive = make_zip(tmp_path / "bundle.zip", [("a/../../evil.txt", b"x")])
    unpack_error(archive, dest)
    assert dest.is_dir()
    (dest / "x").write_text("x")
    with pytest.raises(ValueError, match="new or empty folder"):
        unpack_bundle(archive, dest)


# ------------------------------------------------------------------------------- bad names

BAD_NAMES = {
    "../evil.txt": "'..'",
    "ok/../../evil.txt": "'..'",
    "a\\..\\..\\evil.txt": "'..'",
    "/etc/x": "absolute",
    "\\evil.txt": "absolute",
    "C:/evil.txt": "absolute",
    "a\x1bb.xml": "control character",
}


@pytest.mark.parametrize("name", BAD_NAMES)
def test_zip_member_names_are_checked(tmp_path: Path, dest: Path, name: str) -> None:
    archive = make_zip(tmp_path / "bundle.zip", [("scene.xml", SCENE_XML), (name, b"x")])
    check_member_error(unpack_error(archive, dest), name, BAD_NAMES[name])
    assert not (tmp_path / "evil.txt").exists()


@pytest.mark.parametrize("name", ["../evil.txt", "/etc/x", "a/\x01b"])
def test_tar_member_names_are_checked(tmp_path: Path, dest: Path, name: str) -> None:
    archive = make_tar(
        tmp_path / "b.tar.gz", [tar_member("scene.xml", SCENE_XML), tar_member(name)]
    )
    check_member_error(unpack_error(archive, dest), name)
    assert not (tmp_path / "evil.txt").exists()


def test_zip_name_with_nul(tmp_path: Path, dest: Path) -> None:
    info = zipfile.ZipInfo("scene.xml")
    info.filename = "scene.xml\x00.txt"  # ZipInfo() itself would cut the name at the NUL
    archive = make_zip(tmp_path / "bundle.zip", [(info, SCENE_XML)])
    check_member_error(unpack_error(archive, dest), "scene.xml\x00.txt", "NUL")


@pytest.mark.parametrize(
    ("kind", "words"),
    [
        (tarfile.SYMTYPE, "symbolic link"),
        (tarfile.LNKTYPE, "hard link"),
        (tarfile.CHRTYPE, "device"),
        (tarfile.BLKTYPE, "device"),
        (tarfile.FIFOTYPE, "fifo"),
    ],
)
def test_tar_links_and_devices_are_refused(
    tmp_path: Path, dest: Path, kind: bytes, words: str
) -> None:
    members = [
        tar_member("s/scene.xml", SCENE_XML),
        tar_member("s/link", kind=kind, linkname="/etc/passwd"),
        tar_member("s/after.txt", b"x"),
    ]
    archive = make_tar(tmp_path / "bundle.tar.gz", members)
    check_member_error(unpack_error(archive, dest), "s/link", words, "regular files")


def test_zip_symlink_is_refused(tmp_path: Path, dest: Path) -> None:
    link = zipfile.ZipInfo("mesh.msh")
    link.create_system = 3
    link.external_attr = (stat.S_IFLNK | 0o777) << 16
    archive = make_zip(tmp_path / "bundle.zip", [("scene.xml", SCENE_XML), (link, b"/etc/passwd")])
    check_member_error(unpack_error(archive, dest), "mesh.msh", "symbolic link")


def test_zip_fifo_is_refused(tmp_path: Path, dest: Path) -> None:
    fifo = zipfile.ZipInfo("pipe")
    fifo.external_attr = (stat.S_IFIFO | 0o644) << 16
    archive = make_zip(tmp_path / "bundle.zip", [("scene.xml", SCENE_XML), (fifo, b"")])
    check_member_error(unpack_error(archive, dest), "pipe", "fifo")


def test_duplicate_names(tmp_path: Path, dest: Path) -> None:
    archive = make_zip(tmp_path / "bundle.zip", [("scene.xml", SCENE_XML), ("scene.xml", b"<x/>")])
    check_member_error(unpack_error(archive, dest), "scene.xml", "two members")
    members = [tar_member("s/scene.xml", SCENE_XML), tar_member("./s//scene.xml", b"<x/>")]
    archive = make_tar(tmp_path / "bundle.tar.gz", members)
    check_member_error(unpack_error(archive, dest), "./s//scene.xml", "two members")


def test_file_and_folder_of_the_same_name(tmp_path: Path, dest: Path) -> None:
    archive = make_zip(tmp_path / "bundle.zip", [("a", b"x"), ("a/scene.xml", SCENE_XML)])
    check_member_error(unpack_error(archive, dest), "a/scene.xml", "both a file and a folder")


# ---------------------------------------------------------------------------------- limits


def test_too_many_files(tmp_path: Path, dest: Path) -> None:
    limits = BundleLimits(max_files=3)
    files = [(f"f{i}.txt", b"x") for i in range(5)]
    archive = make_zip(tmp_path / "bundle.zip", files)
    error = unpack_error(archive, dest, limits=limits)
    check_member_error(
        error, "f3.txt", "more than 3 members", "FIIRAY_MAX_BUNDLE_FILES", status=413
    )
    archive = make_tar(tmp_path / "bundle.tar.gz", [tar_member(n, d) for n, d in files])
    error = unpack_error(archive, dest, limits=limits)
    check_member_error(error, "f3.txt", "FIIRAY_MAX_BUNDLE_FILES", status=413)


def test_zip_bomb(tmp_path: Path, dest: Path) -> None:
    archive = tmp_path / "bomb.zip"
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as zf:
        zf.writestr("scene.xml", SCENE_XML)
        with zf.open("zeros.msh", "w") as out:
            for _ in range(100):
                out.write(bytes(1024 * 1024))
    error = unpack_error(archive, dest, limits=BundleLimits(max_unpacked_bytes=10 * 1024**2))
    words = ("more than 10,485,760 bytes", "zip bomb", "FIIRAY_MAX_UNPACKED_BYTES=10485760")
    check_member_error(error, "zeros.msh", *words, status=413)


def test_bytes_are_counted_while_writing(tmp_path: Path, dest: Path) -> None:
    members = [tar_member("scene.xml", SCENE_XML), tar_member("zeros.msh", bytes(4 * 1024**2))]
    archive = make_tar(tmp_path / "bomb.tar.gz", members)
    error = unpack_error(archive, dest, limits=BundleLimits(max_unpacked_bytes=1024**2))
    check_member_error(error, "zeros.msh", "FIIRAY_MAX_UNPACKED_BYTES", status=413)


def test_huge_tar_headers(tmp_path: Path, dest: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(fiiray.bundles, "_MAX_TAR_OVERHEAD", 0)  # plus 2 MiB of read-ahead slack
    info = tarfile.TarInfo("scene.xml")
    info.pax_headers = {"comment": "x" * 4 * 1024**2}  # tarfile would read it all into memory
    archive = make_tar(tmp_path / "bundle.tar.gz", [(info, b"")])
    assert "MiB of headers" in str(unpack_error(archive, dest))


def test_compression_ratio(tmp_path: Path, dest: Path) -> None:
    files = [("scene.xml", SCENE_XML), ("zeros.msh", bytes(4 * 1024**2))]
    archive = make_zip(tmp_path / "bundle.zip", files)
    limits = BundleLimits(ratio_checked_above=1024**2)
    check_member_error(
        unpack_error(archive, dest, limits=limits), "zeros.msh", "times its size", status=413
    )
    # Under the size the ratio is checked from, compressible files pass.
    assert unpack_bundle(archive, dest).name == "scene.xml"


# ----------------------------------------------------------------------- damaged and wrong


def test_corrupt_zip(tmp_path: Path, dest: Path) -> None:
    archive = tmp_path / "bundle.zip"
    archive.write_bytes(b"PK\x03\x04" + bytes(range(200)))
    error = unpack_error(archive, dest)
    assert error.status == 422 and "damaged or truncated" in str(error)
    # A flipped byte in a stored member fails its CRC check, naming the member.
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_STORED) as zf:
        zf.writestr("scene.xml", SCENE_XML)
    data = bytearray(archive.read_bytes())
    data[data.index(b"<scene") + 2] ^= 1
    archive.write_bytes(data)
    check_member_error(unpack_error(archive, dest), "scene.xml", "damaged", "BadZipFile")


def test_truncated_tar_gz(tmp_path: Path, dest: Path) -> None:
    archive = tmp_path / "bundle.tar.gz"
    with tarfile.open(archive, "w:gz") as tar:
        tar.add(CORNELL, arcname="cornell-box")
    archive.write_bytes(archive.read_bytes()[: archive.stat().st_size // 2])
    error = unpack_error(archive, dest)
    assert error.status == 422 and "damaged or truncated" in str(error), str(error)


def test_gzip_without_tar_inside(tmp_path: Path, dest: Path) -> None:
    archive = tmp_path / "scene.xml.gz"
    archive.write_bytes(gzip.compress(SCENE_XML))
    error = unpack_error(archive, dest)
    assert error.status == 422 and ".tar.gz archive is damaged" in str(error)


@pytest.mark.parametrize(
    ("data", "name", "words"),
    [
        (b"\x89PNG\r\n\x1a\n" + bytes(100), "render.png", "none of these"),
        (b"\x00\x01garbage" * 60, "s.zip", "name says zip"),
        (b"", "s.tar.gz", "empty"),
    ],
)
def test_wrong_type(tmp_path: Path, dest: Path, data: bytes, name: str, words: str) -> None:
    upload = tmp_path / name
    upload.write_bytes(data)
    error = unpack_error(upload, dest)
    assert error.status == 415
    for word in (words, ".zip", ".tar.gz", ".xml", name):
        assert word in str(error), str(error)


@pytest.mark.parametrize(
    ("head", "kind"),
    [
        (b"PK\x03\x04rest", "zip"),
        (b"\x1f\x8b\x08\x00", "tar.gz"),
        (bytes(257) + b"ustar\x0000" + bytes(243), "tar"),
        (b'<?xml version="1.0"?><scene/>', "xml"),
        (b"\xef\xbb\xbf \r\n\t<scene/>", "xml"),
        ("\ufeff <scene/>".encode("utf-16-le"), "xml"),
    ],
)
def test_bundle_kind_from_magic_bytes(head: bytes, kind: str) -> None:
    assert bundle_kind(head, "upload.zip" if kind != "zip" else "upload.xml") == kind


def test_no_scene_file(tmp_path: Path, dest: Path) -> None:
    files = [("cornell-box.msh", b"x"), ("notes.xml", MESHES_XML), ("broken.xml", b"<<")]
    error = unpack_error(make_zip(tmp_path / "bundle.zip", files), dest)
    assert error.status == 422 and error.member is None
    for word in (
        "no scene file",
        "root element is <scene>",
        "notes.xml has the root element <meshes>",
        "broken.xml is not readable XML",
    ):
        assert word in str(error), str(error)


def test_two_scene_files(tmp_path: Path, dest: Path) -> None:
    files = [("a/one.xml", SCENE_XML), ("b/two.XML", SCENE_XML), ("m.xml", MESHES_XML)]
    error = unpack_error(make_zip(tmp_path / "bundle.zip", files), dest)
    assert error.status == 422
    for word in ("2 scene files", "a/one.xml, b/two.XML", "keep one"):
        assert word in str(error), str(error)


def test_bundle_error_pickles() -> None:
    error = BundleError("too big", status=413, bundle="b.zip", member="m.msh")
    copy = pickle.loads(pickle.dumps(error))
    assert (copy.status, copy.member, str(copy)) == (413, "m.msh", str(error))
    assert str(error) == "scene bundle 'b.zip', member 'm.msh': too big"

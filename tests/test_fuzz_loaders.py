"""Fuzzing the loaders: every input, however mangled, loads or raises SceneError.

Both runs go through bench/fuzz.py in a subprocess, with the repository as the working folder:
atheris ends its process with sys.exit, a crash in native code must not take pytest with it,
and `python -m bench.fuzz` needs no change to sys.path. Findings go to a temporary folder.
The inputs that once escaped as other exceptions are kept below as regression tests.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from fiiray import SceneError, load_scene

REPO = Path(__file__).resolve().parent.parent
TARGETS = ["xml", "msh", "bmsh", "ply", "obj", "envmap", "texture"]


def fuzz(*args: str, findings: Path, timeout: float) -> list[dict]:
    command = [sys.executable, "-m", "bench.fuzz", "--json", "--findings", str(findings), *args]
    done = subprocess.run(
        command, cwd=REPO, capture_output=True, text=True, timeout=timeout, check=False
    )
    assert done.stdout.strip(), done.stderr[-3000:]
    results = json.loads(done.stdout.strip().splitlines()[-1])
    assert done.returncode == 0, json.dumps(results, indent=1)[-6000:]
    return results


def test_deterministic_mutations_load_or_raise_scene_error(tmp_path: Path) -> None:
    """A few hundred byte flips, truncations, deletions and insertions per format, fixed seed."""
    results = fuzz("--mutations", "400", "--seed", "1", findings=tmp_path, timeout=120)
    assert [r["target"] for r in results] == TARGETS
    for result in results:
        assert result["findings"] == {}, result
        # Every unmutated example loads, so the mutants start from valid files.
        assert result["seeds_loaded"] == result["seeds"] > 0, result
        assert result["inputs"] == result["seeds"] + 400


def test_short_coverage_guided_fuzz_finds_nothing(tmp_path: Path) -> None:
    """atheris for 1000 inputs per format, from the example files: bounded by the count, so a
    busy machine makes the test slower, never different (the time limit is only a backstop)."""
    args = ["--seconds", "120", "--runs", "1000", "--corpus", str(tmp_path / "corpus")]
    results = fuzz(*args, findings=tmp_path / "findings", timeout=900)
    for result in results:
        assert result["findings"] == {} and result["exit_code"] == 0, result
        assert result["inputs"] and result["inputs"] >= 1000, result


# A small scene placing the mesh file as mesh "m", like bench/fuzz.py's fixed scene.
SCENE = """<scene version="2">
  {declaration}
  <camera><pos x="0" y="0" z="5"/><lookAt x="0" y="0" z="0"/><up x="0" y="1" z="0"/></camera>
  <materials><mat type="diffuse" name="grey"/></materials>
  <objects><obj name="o"><prim name="m" material="grey"/></obj></objects>
</scene>
"""

# Inputs that fuzzing found escaping as other exceptions (or minimal forms of them), with the
# error they give now: (mesh file name, its bytes, a regex the SceneError must match).
REGRESSIONS = {
    # A negative list length in an ASCII PLY: plyfile raised OverflowError (uint8 length).
    "ply-negative-list-length": (
        "mesh.ply",
        b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        b"property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
        b"end_header\n0 0 0\n1 0 0\n0 1 0\n-11 0 1 2\n",
        "cannot read the PLY file",
    ),
    # An ASCII PLY header claiming 4294967295 faces: plyfile allocated an array for all of
    # them up front (MemoryError for 32 GiB; smaller counts could exhaust memory instead).
    "ply-huge-element-count": (
        "mesh.ply",
        b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        b"property float z\nelement face 4294967295\nproperty list uchar int vertex_indices\n"
        b"end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
        r"header line 7: the header declares 4294967295 'face' elements but only 27 bytes",
    ),
    # A control character that Python's str.split() takes for a space but numpy does not
    # (\x1f): locating the bad number counted one token too many, an IndexError.
    "obj-unit-separator-in-number": (
        "mesh.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\x1fx\nf 1 2 3\n",
        r"line 3: '0\\x1fx' is not a number",
    ),
    # Bytes that are not UTF-8 in a face corner: the native parser's message carried them into
    # a Python str (UnicodeDecodeError); the offending text now travels as bytes.
    "obj-invalid-utf8-in-corner": (
        "mesh.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2/\xff 3\n",
        "line 4: face corner '2/\ufffd' has '\ufffd', not a whole number",
    ),
    # The same in a .msh: a no-break space inside a number named the wrong value.
    "msh-no-break-space-in-number": (
        "mesh.msh",
        '<meshes><mesh name="m"><positions>0 0 0 1 0 0 0 1 0</positions>'
        "<triangles>0 1\u00a02 0</triangles></mesh></meshes>".encode(),
        r"value 2 \('1\\xa02'\) is not a number",
    ),
}


@pytest.mark.parametrize("case", list(REGRESSIONS))
def test_fuzz_findings_now_raise_scene_error(case: str, tmp_path: Path) -> None:
    name, data, message = REGRESSIONS[case]
    (tmp_path / name).write_bytes(data)
    if name.endswith(".msh"):
        declaration = f'<geometryFile path="{name}"/>'
    else:
        declaration = f'<mesh name="m" path="{name}"/>'
    scene = tmp_path / "scene.xml"
    scene.write_text(SCENE.format(declaration=declaration), encoding="utf-8")
    with pytest.raises(SceneError, match=message):
        load_scene(scene)

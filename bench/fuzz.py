"""Fuzzing of the scene and mesh loaders: every input must load or raise SceneError.

    python -m bench.fuzz --seconds 60 --target all      # coverage-guided, with atheris
    python -m bench.fuzz --mutations 300 --target all   # deterministic byte mutations, no atheris

Targets: ``xml`` fuzzes the scene file itself (in a folder holding the mesh and image files the
example scenes refer to); ``msh``, ``bmsh``, ``ply`` and ``obj`` fuzz a mesh file that a fixed
small scene places; ``texture`` fuzzes an image texture (PNG and EXR seeds) that a uv-mapped
mesh's colour reads; ``envmap`` fuzzes the image of an image environment (EXR, HDR and PNG seeds,
all named map.exr: OpenImageIO goes by the content). Each input goes through
:func:`fiiray.load_scene` (parse, mesh and image readers, native builder). An input that raises
anything but SceneError is a finding: its bytes and traceback are written to
``bench/results/fuzz-findings/`` (one file per distinct place of failure), and the run exits
with status 1. Seed corpora are the committed files under ``scenes/`` (files over
16 KiB are left out, as they slow every mutation down) plus small meshes written by
``fiiray.meshio`` with normals and uvs, so each reader's optional paths are seeded too.

atheris runs each target in its own process (``atheris.Fuzz`` ends with ``sys.exit``); the
parent collects the run counts from libFuzzer's output. fiiray is imported only inside
``atheris.instrument_imports()``, so the loader's bytecode reports coverage to the fuzzer.
"""

from __future__ import annotations

import argparse
import atexit
import hashlib
import json
import logging
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time
import traceback
import warnings
import zlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["TARGETS", "Harness", "mutate", "run_mutations", "seed_files"]

TARGETS = ("xml", "msh", "bmsh", "ply", "obj", "envmap", "texture")
REPO = Path(__file__).resolve().parent.parent
SCENES = REPO / "scenes"
DEFAULT_FINDINGS = REPO / "bench" / "results" / "fuzz-findings"
DEFAULT_CORPUS = REPO / "bench" / "results" / "tmp" / "fuzz-corpus"
MAX_SEED_BYTES = 16 * 1024
# Every input is written to a file before loading; on a disk-backed /tmp the write costs more
# than the load, so scratch folders go to RAM where the system has it.
_SCRATCH_ROOT = "/dev/shm" if Path("/dev/shm").is_dir() else None
# Modules whose bytecode atheris instruments: the loader and the parsers it relies on.
INSTRUMENTED = ["fiiray", "plyfile", "defusedxml"]

_EXTENSION = {
    "xml": ".xml",
    "msh": ".msh",
    "bmsh": ".bmsh",
    "ply": ".ply",
    "obj": ".obj",
    "envmap": ".exr",
    "texture": ".png",
}
# Files the example scenes read besides meshes, copied beside mutated scene files.
_SUPPORT_EXTENSIONS = (".msh", ".bmsh", ".ply", ".obj", ".exr", ".png")
# The fixed scene for the mesh targets: the fuzzed file is mesh "m", placed once, under a light
# so the scene is complete (camera, material, emitter) and loading reaches the native builder.
_FIXED_SCENE = """<?xml version="1.0" encoding="utf-8"?>
<scene version="2">
  {declaration}
  <renderSettings>
    <imageWidth>4</imageWidth><imageHeight>4</imageHeight><threads>1</threads>
  </renderSettings>
  <environment><type>constant</type><color r="1" g="1" b="1"/></environment>
  <camera><pos x="0" y="0" z="5"/><lookAt x="0" y="0" z="0"/><up x="0" y="1" z="0"/></camera>
  <materials><mat type="diffuse" name="grey"/></materials>
  <objects><obj name="o"><scale value="2"/><prim name="m" material="grey"/></obj></objects>
</scene>
"""
# The fixed scene for the envmap target: the fuzzed file is its environment map.
_ENVMAP_SCENE = """<scene version="2">
  <renderSettings>
    <imageWidth>4</imageWidth><imageHeight>4</imageHeight><threads>1</threads>
  </renderSettings>
  <environment type="image" path="map.exr"/>
  <camera><pos x="0" y="0" z="5"/><lookAt x="0" y="0" z="0"/><up x="0" y="1" z="0"/></camera>
</scene>
"""
# The fixed scene for the texture target: the fuzzed file is the image texture of a uv-mapped
# mesh's diffuse colour.
_TEXTURE_SCENE = """<scene version="2">
  <mesh name="m" path="mesh.bmsh"/>
  <renderSettings>
    <imageWidth>4</imageWidth><imageHeight>4</imageHeight><threads>1</threads>
  </renderSettings>
  <environment type="constant"><color r="1" g="1" b="1"/></environment>
  <camera><pos x="0" y="0" z="5"/><lookAt x="0" y="0" z="0"/><up x="0" y="1" z="0"/></camera>
  <textures><texture type="image" name="t" path="texture.png"/></textures>
  <materials><mat type="diffuse" name="textured"><color texture="t"/></mat></materials>
  <objects><obj name="o"><prim name="m" material="textured"/></obj></objects>
</scene>
"""
_DECLARATION = {
    "msh": '<geometryFile path="mesh.msh"/>',
    "bmsh": '<mesh name="m" path="mesh.bmsh"/>',
    "ply": '<mesh name="m" path="mesh.ply"/>',
    "obj": '<mesh name="m" path="mesh.obj"/>',
}


# ------------------------------------------------------------------------------ seeds


def _committed_files() -> list[Path]:
    # Only what a fresh clone has: generated scenes (instancing/) are ignored by git.
    try:
        listed = subprocess.run(
            ["git", "ls-files", "scenes"], cwd=REPO, capture_output=True, text=True, check=True
        ).stdout.split()
        return [REPO / name for name in listed]
    except (OSError, subprocess.CalledProcessError):
        return sorted(p for p in SCENES.rglob("*") if p.is_file() and "instancing" not in p.parts)


def seed_files(target: str) -> list[Path]:
    """The example files of the target's format, small enough to mutate quickly."""
    extension = _EXTENSION[target]
    return sorted(
        p
        for p in _committed_files()
        if p.suffix.lower() == extension and p.stat().st_size <= MAX_SEED_BYTES
    )


def _octahedron() -> Any:
    import numpy as np

    from fiiray.meshio import MeshData

    positions = np.array(
        [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], np.float32
    )
    faces = [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5)]
    faces.append((0, 3, 5))
    uvs = (positions[:, :2] + 1) / 2
    return MeshData(positions, np.array(faces, np.uint32), positions.copy(), uvs, name="m")


def generated_seeds(target: str, folder: Path) -> list[Path]:
    """Small meshes with normals and uvs in the target's format (the examples lack some)."""
    from fiiray import meshio

    if target == "envmap":
        return _generated_maps(folder)
    if target == "texture":
        return _generated_textures(folder)
    mesh = _octahedron()
    out = folder / f"generated{_EXTENSION[target]}"
    if target == "msh":
        meshio.write_msh(out, [mesh])
    elif target == "bmsh":
        meshio.write_bmsh(out, mesh)
    elif target == "ply":
        meshio.write_ply(out, mesh, binary=True)
        ascii_out = folder / "generated-ascii.ply"
        meshio.write_ply(ascii_out, mesh, binary=False)
        return [out, ascii_out]
    elif target == "obj":
        meshio.write_obj(out, mesh)
    else:
        return []
    return [out]


def _write_images(folder: Path, images: list[tuple[str, Any, str]]) -> list[Path]:
    """Writes each (file name, pixels (h, w, c), OpenImageIO format) into `folder`."""
    import numpy as np
    import OpenImageIO as oiio

    paths = []
    for name, pixels, fmt in images:
        h, w, c = pixels.shape
        out = oiio.ImageOutput.create(str(folder / name))
        out.open(str(folder / name), oiio.ImageSpec(w, h, c, fmt))
        out.write_image(np.ascontiguousarray(pixels))
        out.close()
        paths.append(folder / name)
    return paths


def _generated_maps(folder: Path) -> list[Path]:
    """Small lat-long maps: half-float EXR with alpha, grey float EXR, Radiance HDR, 8-bit PNG."""
    import numpy as np

    v = np.linspace(0.1, 2.0, 8, dtype=np.float32)[:, None, None]
    maps = [
        (
            "rgba.exr",
            np.concatenate([np.broadcast_to(v, (8, 16, 3)), np.ones((8, 16, 1))], 2),
            "half",
        ),
        ("grey.exr", np.broadcast_to(v, (8, 16, 1)), "float"),
        ("sky.hdr", np.broadcast_to(v, (8, 16, 3)), "float"),
        ("sky.png", np.broadcast_to(np.clip(v, 0, 1) * 255, (8, 16, 3)).astype(np.uint8), "uint8"),
    ]
    return _write_images(folder, maps)


def _generated_textures(folder: Path) -> list[Path]:
    """Small textures: 8-bit grey, RGB and RGBA PNGs and a float EXR (any image format loads
    whatever the extension says: the reader goes by the content)."""
    import numpy as np

    ramp = np.linspace(0, 255, 16, dtype=np.float32)[None, :, None]
    textures = [
        ("grey.png", np.broadcast_to(ramp, (4, 16, 1)).astype(np.uint8), "uint8"),
        ("rgb.png", np.broadcast_to(ramp, (4, 16, 3)).astype(np.uint8), "uint8"),
        ("rgba.png", np.broadcast_to(ramp, (4, 16, 4)).astype(np.uint8), "uint8"),
        ("float.exr", np.broadcast_to(ramp / 255, (4, 16, 3)).astype(np.float32), "float"),
    ]
    return _write_images(folder, textures)


def seed_inputs(target: str, scratch: Path) -> list[bytes]:
    """Every seed's bytes; .msh seeds get their first mesh renamed "m" (the fixed scene's)."""
    data = [p.read_bytes() for p in seed_files(target)]
    data += [p.read_bytes() for p in generated_seeds(target, scratch)]
    if target == "msh":
        data = [re.sub(rb'<mesh name="[^"]*"', b'<mesh name="m"', d, count=1) for d in data]
    return data


# ------------------------------------------------------------------------------ harness


@dataclass
class Finding:
    signature: str
    path: Path
    count: int = 1


@dataclass
class Harness:
    """Writes each input into a scene folder, loads the scene and sorts the outcome."""

    target: str
    folder: Path
    findings_dir: Path
    loaded: int = 0
    refused: int = 0
    failed: int = 0
    findings: dict[str, Finding] = field(default_factory=dict)

    def __post_init__(self) -> None:
        # Imported here, not at the top: under atheris this runs inside instrument_imports().
        from fiiray import SceneError, load_scene

        self._load: Callable[[Path], Any] = load_scene
        self._scene_error = SceneError
        self.folder.mkdir(parents=True, exist_ok=True)
        if self.target == "xml":
            self.input_path = self.folder / "scene.xml"
            self._install_support_meshes()
        elif self.target == "envmap":
            self.input_path = self.folder / "map.exr"
            (self.folder / "scene.xml").write_text(_ENVMAP_SCENE, encoding="utf-8")
        elif self.target == "texture":
            from fiiray import meshio

            self.input_path = self.folder / "texture.png"
            meshio.write_bmsh(self.folder / "mesh.bmsh", _octahedron())
            (self.folder / "scene.xml").write_text(_TEXTURE_SCENE, encoding="utf-8")
        else:
            self.input_path = self.folder / f"mesh{_EXTENSION[self.target]}"
            scene = _FIXED_SCENE.format(declaration=_DECLARATION[self.target])
            (self.folder / "scene.xml").write_text(scene, encoding="utf-8")
        self.scene_path = self.folder / "scene.xml"
        # The loader logs a warning for every unused mesh or dark scene; millions of them
        # would bury libFuzzer's own output.
        logging.getLogger("fiiray").setLevel(logging.ERROR)

    def _install_support_meshes(self) -> None:
        """The mesh and image files the example scenes name, so mutated scenes get past their
        lookup; large meshes and textures are replaced by small ones of the same format and name."""
        from fiiray import meshio

        small = _octahedron()
        for path in _committed_files():
            if path.suffix.lower() not in _SUPPORT_EXTENSIONS:
                continue
            out = self.folder / path.name
            if path.stat().st_size <= MAX_SEED_BYTES:
                shutil.copyfile(path, out)
            elif path.suffix == ".ply":
                meshio.write_ply(out, small)
            elif path.suffix == ".bmsh":
                meshio.write_bmsh(out, small)
            elif path.suffix == ".obj":
                meshio.write_obj(out, small)
            elif path.suffix == ".png":
                shutil.copyfile(_generated_textures(self.folder)[1], out)

    def run(self, data: bytes) -> bool:
        """Loads one input; False (and a recorded finding) unless it loads or raises
        SceneError."""
        self.input_path.write_bytes(data)
        try:
            self._load(self.scene_path)
        except self._scene_error:
            self.refused += 1
            return True
        except Exception as error:  # noqa: BLE001 - anything else is exactly what we look for
            self.failed += 1
            self.record(data, error)
            return False
        self.loaded += 1
        return True

    def record(self, data: bytes, error: Exception) -> None:
        frames = traceback.extract_tb(error.__traceback__)
        inner = frames[-1] if frames else None
        where = f"{Path(inner.filename).name}:{inner.lineno}" if inner else "?"
        signature = f"{type(error).__name__} at {where}"
        if signature in self.findings:
            self.findings[signature].count += 1
            return
        digest = hashlib.sha1(data).hexdigest()[:12]
        self.findings_dir.mkdir(parents=True, exist_ok=True)
        path = self.findings_dir / f"{self.target}-{digest}{_EXTENSION[self.target]}"
        path.write_bytes(data)
        text = "".join(traceback.format_exception(error))
        path.with_suffix(path.suffix + ".txt").write_text(
            f"target: {self.target}\nsignature: {signature}\n\n{text}", encoding="utf-8"
        )
        self.findings[signature] = Finding(signature, path)
        print(f"FINDING {signature}: {path}", file=sys.stderr, flush=True)


# ------------------------------------------------------------------------------ mutations


_INTERESTING = [b"0", b"-1", b"1e309", b"nan", b"4294967295", b"\x00", b"\xff", b"<", b'"', b" "]


def mutate(data: bytes, rng: random.Random) -> bytes:
    """One random mutation of `data`: bit flips, byte or token replacement, truncation,
    deletion, duplication or insertion of a span (the edits libFuzzer starts with)."""
    out = bytearray(data)
    kind = rng.randrange(6)
    if not out:
        kind = 5
    if kind == 0:
        for _ in range(rng.randint(1, 8)):
            i = rng.randrange(len(out))
            out[i] ^= 1 << rng.randrange(8)
    elif kind == 1:
        i = rng.randrange(len(out))
        out[i : i + rng.randint(1, 4)] = rng.choice(_INTERESTING)
    elif kind == 2:
        del out[rng.randrange(len(out)) :]
    elif kind == 3:
        i = rng.randrange(len(out))
        del out[i : i + rng.randint(1, 64)]
    elif kind == 4:
        i = rng.randrange(len(out))
        j = min(len(out), i + rng.randint(1, 64))
        out[j:j] = out[i:j]
    else:
        i = rng.randrange(len(out) + 1)
        out[i:i] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 8)))
    return bytes(out)


def _mutants(seeds: list[bytes], count: int, seed: int, target: str) -> Iterator[bytes]:
    # crc32, not hash(): str hashes change from process to process.
    rng = random.Random(seed * 1_000_003 + zlib.crc32(target.encode()))
    for index in range(count):
        data = seeds[index % len(seeds)]
        for _ in range(rng.choice([1, 1, 2, 4])):  # sometimes stack a few edits
            data = mutate(data, rng)
        yield data


def run_mutations(
    target: str, count: int, seed: int, findings_dir: Path, scratch: Path
) -> dict[str, Any]:
    """Loads the seeds and `count` deterministic mutants of them; returns the tallies."""
    harness = Harness(target, scratch / target, findings_dir)
    seeds = seed_inputs(target, scratch)
    started = time.perf_counter()
    for data in seeds:
        harness.run(data)
    seeds_loaded = harness.loaded
    for data in _mutants(seeds, count, seed, target):
        harness.run(data)
    return {
        "target": target,
        "mode": "mutations",
        "seeds": len(seeds),
        "seeds_loaded": seeds_loaded,
        "inputs": len(seeds) + count,
        "loaded": harness.loaded,
        "refused": harness.refused,
        "seconds": round(time.perf_counter() - started, 2),
        "findings": {f.signature: [str(f.path), f.count] for f in harness.findings.values()},
    }


# ------------------------------------------------------------------------------ atheris


def _instrument_package(atheris: Any, package: str) -> int:
    """Instruments every Python function and method defined in `package`'s modules."""
    import inspect
    import types

    seen: set[int] = set()

    def visit(obj: Any, module: str) -> None:
        if id(obj) in seen:
            return
        seen.add(id(obj))
        if isinstance(obj, types.FunctionType) and obj.__module__ == module:
            atheris.instrument_func(obj)
        elif inspect.isclass(obj) and obj.__module__ == module:
            for member in vars(obj).values():
                target = (
                    member.__func__ if isinstance(member, (staticmethod, classmethod)) else member
                )
                if isinstance(target, property):
                    for accessor in (target.fget, target.fset, target.fdel):
                        if accessor is not None:
                            visit(accessor, module)
                else:
                    visit(target, module)

    for name, module in list(sys.modules.items()):
        if name == package or name.startswith(package + "."):
            for value in list(vars(module).values()):
                visit(value, name)
    return len(seen)


def _worker(args: argparse.Namespace) -> None:
    """One target under atheris, in this process; never returns (libFuzzer exits)."""
    import atheris

    with atheris.instrument_imports(include=INSTRUMENTED):
        import fiiray  # noqa: F401 - imported for its instrumentation
        import fiiray.meshio
        import fiiray.scene_loader  # noqa: F401
    # An editable install loads fiiray through scikit-build-core's own loader, whose modules
    # instrument_imports() wraps but does not instrument (coverage stays flat), so fiiray's
    # functions are instrumented one by one here (for a regular install, where the hook did
    # instrument them, this only adds counters).
    _instrument_package(atheris, "fiiray")
    warnings.simplefilter("ignore")  # numpy's overflow warnings for absurd values are expected
    corpus = Path(args.corpus) / args.worker
    corpus.mkdir(parents=True, exist_ok=True)
    scratch = Path(args.scratch) / args.worker  # the parent removes it afterwards
    scratch.mkdir(parents=True, exist_ok=True)
    for data in seed_inputs(args.worker, scratch):
        (corpus / f"seed-{hashlib.sha1(data).hexdigest()[:12]}").write_bytes(data)
    harness = Harness(args.worker, scratch / "scene", Path(args.findings))
    max_len = max(4096, *(p.stat().st_size for p in corpus.iterdir()))
    # libFuzzer prints its run count only when it stops the run itself (-max_total_time), not
    # when atheris does (-atheris_runs), so the harness keeps its own count for the parent,
    # written every 100 inputs (libFuzzer's exit skips Python's atexit) and at a Python exit.
    stats = scratch / "stats.json"

    def write_stats() -> None:
        inputs = harness.loaded + harness.refused + harness.failed
        stats.write_text(json.dumps({"inputs": inputs, "loaded": harness.loaded}), encoding="utf-8")

    atexit.register(write_stats)

    def test_one_input(data: bytes) -> None:
        harness.run(data)
        if (harness.loaded + harness.refused + harness.failed) % 100 == 0:
            write_stats()

    libfuzzer = [
        sys.argv[0],
        f"-max_total_time={args.seconds}",
        f"-seed={args.seed + 1}",  # libFuzzer's seed 0 means "pick one at random"
        f"-max_len={max_len}",
        "-timeout=60",
        "-rss_limit_mb=4096",
        f"-artifact_prefix={Path(args.findings)}/{args.worker}-",
        "-print_final_stats=1",
        str(corpus),
    ]
    if args.runs:
        libfuzzer.insert(1, f"-atheris_runs={args.runs}")
    Path(args.findings).mkdir(parents=True, exist_ok=True)
    atheris.Setup(libfuzzer, test_one_input)
    atheris.Fuzz()


def _fuzz_target(args: argparse.Namespace, target: str, scratch: Path) -> dict[str, Any]:
    command = [sys.executable, "-m", "bench.fuzz", "--worker", target, "--scratch", str(scratch)]
    command += ["--seconds", str(args.seconds), "--runs", str(args.runs), "--seed", str(args.seed)]
    command += ["--findings", str(args.findings), "--corpus", str(args.corpus)]
    before = set(Path(args.findings).glob(f"{target}-*")) if Path(args.findings).exists() else set()
    started = time.perf_counter()
    done = subprocess.run(command, cwd=REPO, capture_output=True, text=True)
    seconds = time.perf_counter() - started
    log = done.stderr
    runs = re.findall(r"Done (\d+) runs in (\d+) second", log)
    counted = scratch / target / "stats.json"
    inputs = json.loads(counted.read_text())["inputs"] if counted.exists() else None
    if runs:
        inputs = max(inputs or 0, int(runs[-1][0]))
    coverage = re.findall(r"cov: (\d+) ft: (\d+)", log)
    after = set(Path(args.findings).glob(f"{target}-*")) if Path(args.findings).exists() else set()
    new = sorted(str(p) for p in after - before if not p.name.endswith(".txt"))
    crashed = done.returncode != 0 and not new
    return {
        "target": target,
        "mode": "atheris",
        "inputs": inputs,
        "seconds": round(seconds, 1),
        "coverage": {"cov": int(coverage[-1][0]), "ft": int(coverage[-1][1])} if coverage else None,
        "exit_code": done.returncode,
        "findings": {path: 1 for path in new},
        "log_tail": log[-3000:] if (crashed or new) else "",
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.fuzz", description=__doc__)
    parser.add_argument("--target", choices=[*TARGETS, "all"], default="all")
    parser.add_argument("--seconds", type=int, default=60, help="atheris time per target")
    parser.add_argument("--runs", type=int, default=0, help="atheris inputs per target (0: any)")
    parser.add_argument("--mutations", type=int, default=0, help="deterministic mode: inputs")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--findings", default=str(DEFAULT_FINDINGS))
    parser.add_argument("--corpus", default=str(DEFAULT_CORPUS), help="atheris working corpus")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--worker", choices=TARGETS, help=argparse.SUPPRESS)
    parser.add_argument("--scratch", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        _worker(args)
    targets = TARGETS if args.target == "all" else (args.target,)
    results = []
    with tempfile.TemporaryDirectory(prefix="fiiray-fuzz-", dir=_SCRATCH_ROOT) as scratch:
        for target in targets:
            if args.mutations:
                warnings.simplefilter("ignore")
                result = run_mutations(
                    target, args.mutations, args.seed, Path(args.findings), Path(scratch)
                )
            else:
                result = _fuzz_target(args, target, Path(scratch))
            results.append(result)
            if not args.json:
                print(
                    f"{target:5} {result['mode']:9} inputs {result['inputs']} in "
                    f"{result['seconds']} s, findings: {len(result['findings'])}",
                    flush=True,
                )
                for name in result["findings"]:
                    print(f"      {name}")
    if args.json:
        print(json.dumps(results))
    failed = any(r["findings"] or r.get("exit_code", 0) not in (0, None) for r in results)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

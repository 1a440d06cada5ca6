"""The two ray casters under test behind one interface: intersect(origins, directions, threads).

fiiRay is driven through Scene.intersect of the native module, Embree through embreex
(rtcIntersect1 per ray from a compiled loop that releases the GIL). Both return t (inf on a miss)
and the primitive index, so the comparison code does not care which engine it talks to.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from bench.meshes import Mesh

Hits = tuple[np.ndarray, np.ndarray]  # t float32 (N,), prim int32 (N,)


def _split_threads(
    fn: Callable[[np.ndarray, np.ndarray], Hits],
    origins: np.ndarray,
    directions: np.ndarray,
    threads: int,
) -> Callable[[], Hits]:
    """A call running `fn` on `threads` interleaved slices in Python threads (fn must release
    the GIL). The slicing is done here, once, so that timing the call does not time copies."""
    if threads <= 1:
        return lambda: fn(origins, directions)
    # Contiguous blocks could give one thread most of the rays that miss; interleave instead.
    parts = [
        (np.ascontiguousarray(origins[i::threads]), np.ascontiguousarray(directions[i::threads]))
        for i in range(threads)
    ]
    n = len(origins)

    def run() -> Hits:
        with ThreadPoolExecutor(threads) as pool:
            results = list(pool.map(lambda p: fn(*p), parts))
        t = np.empty(n, np.float32)
        prim = np.empty(n, np.int32)
        for i, (ti, pi) in enumerate(results):
            t[i::threads], prim[i::threads] = ti, pi
        return t, prim

    return run


class FiirayTracer:
    """A fiiRay Scene with the mesh as one instance (identity unless `transform` is given)."""

    name = "fiiRay"

    def __init__(
        self, mesh: Mesh, transform: np.ndarray | None = None, build_threads: int = 2
    ) -> None:
        from fiiray import _native

        builder = _native.SceneBuilder()
        start = time.perf_counter()
        mesh_id = builder.add_mesh(mesh.positions, mesh.indices, threads=build_threads)
        material = builder.add_material("diffuse", {})
        xf = np.eye(4) if transform is None else np.asarray(transform, np.float64)
        builder.add_instance(mesh_id, xf, material)
        self.scene = builder.build(threads=build_threads)
        self.build_seconds = time.perf_counter() - start
        self.dropped = int(builder.mesh_dropped(mesh_id))
        self._threads_keyword = self._accepts_threads_keyword()

    def _accepts_threads_keyword(self) -> bool:
        # The contract gives Scene.intersect no thread count; if a later native version adds one,
        # use it, otherwise parallelise from Python (intersect releases the GIL).
        probe = np.zeros((1, 3), np.float32), np.array([[0, 0, 1]], np.float32)
        try:
            self.scene.intersect(*probe, threads=1)
        except TypeError:
            return False
        return True

    @property
    def threading(self) -> str:
        return "native threads argument" if self._threads_keyword else "Python threads"

    def _intersect1(self, origins: np.ndarray, directions: np.ndarray) -> Hits:
        if self._threads_keyword:
            t, prim, _ = self.scene.intersect(origins, directions, threads=1)
        else:
            t, prim, _ = self.scene.intersect(origins, directions)
        return np.asarray(t, np.float32), np.asarray(prim, np.int32)

    def prepare(
        self, origins: np.ndarray, directions: np.ndarray, threads: int
    ) -> Callable[[], Hits]:
        """A call that casts the rays with `threads` threads, set up so only casting is timed."""
        if not self._threads_keyword:
            return _split_threads(self._intersect1, origins, directions, threads)

        def run() -> Hits:
            t, prim, _ = self.scene.intersect(origins, directions, threads=threads)
            return np.asarray(t, np.float32), np.asarray(prim, np.int32)

        return run

    def intersect(self, origins: np.ndarray, directions: np.ndarray, threads: int) -> Hits:
        return self.prepare(origins, directions, threads)()


class EmbreeTracer:
    name = "Embree"

    def __init__(self, mesh: Mesh) -> None:
        from embreex.mesh_construction import TriangleMesh
        from embreex.rtcore_scene import EmbreeScene

        start = time.perf_counter()
        self.scene = EmbreeScene()
        TriangleMesh(self.scene, mesh.positions, mesh.indices.astype(np.int32))
        # embreex commits (builds the BVH) on the first query; do it now so it is not timed
        # as ray casting.
        self.scene.run(np.zeros((1, 3), np.float32), np.array([[0, 0, 1]], np.float32))
        self.build_seconds = time.perf_counter() - start

    def _intersect1(self, origins: np.ndarray, directions: np.ndarray) -> Hits:
        out = self.scene.run(origins, directions, output=1)
        hit = out["geomID"] != -1
        t = np.where(hit, out["tfar"], np.inf).astype(np.float32)
        return t, np.where(hit, out["primID"], -1).astype(np.int32)

    def prepare(
        self, origins: np.ndarray, directions: np.ndarray, threads: int
    ) -> Callable[[], Hits]:
        return _split_threads(self._intersect1, origins, directions, threads)

    def intersect(self, origins: np.ndarray, directions: np.ndarray, threads: int) -> Hits:
        return self.prepare(origins, directions, threads)()


@dataclass(frozen=True)
class Disagreement:
    strict: float  # hit/miss differs, or t differs by more than rel_tol relative
    beyond_precision: float  # the same, but t near 0 compared with an absolute tolerance
    prim: float  # both hit different primitives (ties on shared edges count; informational)


def disagreement(a: Hits, b: Hits, rel_tol: float = 1e-4, scale: float = 0.0) -> Disagreement:
    """Fractions of rays on which two engines' results differ.

    `strict` is the plain relative test. A ray starting almost on a surface has a t of a few
    float32 ulps of the coordinates, where relative agreement is impossible for any engine;
    `beyond_precision` therefore compares t below 1% of `scale` (the scene's size) with the
    absolute tolerance rel_tol * 0.01 * scale instead.
    """
    ta, pa = a
    tb, pb = b
    hit_a, hit_b = np.isfinite(ta), np.isfinite(tb)
    both = hit_a & hit_b
    diff = np.zeros(len(ta))
    diff[both] = np.abs(ta[both].astype(np.float64) - tb[both])
    magnitude = np.abs(np.where(both, tb, 0.0)).astype(np.float64)
    strict = (hit_a != hit_b) | (both & (diff > rel_tol * np.maximum(magnitude, 1e-30)))
    floor = np.maximum(magnitude, 0.01 * scale)
    loose = (hit_a != hit_b) | (both & (diff > rel_tol * np.maximum(floor, 1e-30)))
    return Disagreement(
        strict=float(strict.mean()),
        beyond_precision=float(loose.mean()),
        prim=float((both & (pa != pb)).mean()),
    )

"""Geometric robustness of the native core.

Watertight ray-triangle intersection (closed meshes never leak, whatever the scale), ray
re-spawning without self-intersection, invalid rays, degenerate triangles, and agreement with a
brute-force float64 reference. Every random input comes from a fixed seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from scene_factory import (  # noqa: E402
    apply,
    box,
    compose,
    icosphere,
    jittered_sphere,
    make_scene,
    quad,
    render,
    rotate,
    scale,
    translate,
    triangle_soup,
    vertex_normals,
)

JITTER = 0.02
# The unit sphere, 5120 triangles; float64 positions, cast to float32 by the scene builder.
UNIT_SPHERE = jittered_sphere(subdivisions=4, jitter=JITTER, seed=7)
# Every radius lies in [1 - JITTER, 1 + JITTER]; chords sag below the vertices by < 1e-3.
MIN_RADIUS, MAX_RADIUS = 1 - JITTER - 1e-3, 1 + JITTER

# (scale, centre): the sphere is scaled and moved far from the origin, where float32 spacing
# is coarse, so the tests cover both tiny absolute and huge absolute coordinates.
PLACEMENTS = {
    "1e-3": (1e-3, (3e-3, -2e-3, 1e-3)),
    "1": (1.0, (1.0, 2.0, 3.0)),
    "1e5": (1e5, (1e5, -2e5, 5e4)),
}


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def f32(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float32)


def random_directions(rng: np.random.Generator, n: int) -> np.ndarray:
    return unit(rng.normal(size=(n, 3)))


def cone_directions(rng: np.random.Generator, axes: np.ndarray, max_degrees: float) -> np.ndarray:
    """Unit directions within max_degrees of each (unit) axis."""
    helper = np.where(np.abs(axes[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
    u = unit(np.cross(axes, helper))
    v = np.cross(axes, u)
    cos_max = np.cos(np.radians(max_degrees))
    cos_t = rng.uniform(cos_max, 1, len(axes))[:, None]
    sin_t = np.sqrt(1 - cos_t**2)
    phi = rng.uniform(0, 2 * np.pi, len(axes))[:, None]
    return cos_t * axes + sin_t * (np.cos(phi) * u + np.sin(phi) * v)


@dataclass
class PlacedSphere:
    scene: object
    world: np.ndarray  # (V, 3) float64 world positions of the stored float32 vertices
    indices: np.ndarray
    centre: np.ndarray
    scale: float


def place_sphere(name: str, via: str) -> PlacedSphere:
    """The jittered sphere at a placement, either baked into the mesh or by an instance."""
    s, c = PLACEMENTS[name]
    positions, indices = UNIT_SPHERE
    m = compose(translate(c), scale(s))
    if via == "mesh":
        stored = f32(apply(m, positions))
        built = make_scene([(stored, indices)], [(0, np.eye(4), 0)])
        world = stored.astype(float)
    else:
        stored = f32(positions)
        built = make_scene([(stored, indices)], [(0, m, 0)])
        world = apply(m, stored.astype(float))
    return PlacedSphere(built.scene, world, indices, np.asarray(c, float), s)


@pytest.fixture(
    scope="module",
    params=[(n, v) for n in PLACEMENTS for v in ("mesh", "instance")],
    ids=lambda p: f"{p[0]}-{p[1]}",
)
def sphere(request: pytest.FixtureRequest) -> PlacedSphere:
    return place_sphere(*request.param)


def unique_edges(indices: np.ndarray) -> np.ndarray:
    e = np.concatenate([indices[:, [0, 1]], indices[:, [1, 2]], indices[:, [2, 0]]])
    return np.unique(np.sort(e, axis=1), axis=0)


def describe_misses(o: np.ndarray, d: np.ndarray, missed: np.ndarray) -> str:
    k = np.flatnonzero(missed)[:3]
    return "; ".join(f"o={o[i].tolist()} d={d[i].tolist()}" for i in k)


# ----------------------------------------------------------------------------------------------
# 1. Watertightness


def test_closed_sphere_fixture_is_closed_and_outward() -> None:
    # The watertightness tests are only meaningful if the mesh really is closed.
    positions, indices = UNIT_SPHERE
    directed = {
        tuple(e)
        for e in np.concatenate(
            [indices[:, [0, 1]], indices[:, [1, 2]], indices[:, [2, 0]]]
        ).tolist()
    }
    assert len(directed) == 3 * len(indices), "an edge is used twice in the same direction"
    assert all((b, a) in directed for a, b in directed), "an edge has no opposite half-edge"
    tri = positions[indices]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert np.all(np.einsum("ij,ij->i", normals, tri.mean(axis=1)) > 0)
    assert len(indices) >= 5000


def test_random_interior_rays_never_escape(sphere: PlacedSphere) -> None:
    """1M rays from inside the closed sphere, half of them starting just under the surface."""
    rng = np.random.default_rng(11)
    n = 1_000_000
    half = n // 2
    # Deep interior: uniform in the ball of radius 0.95 (inside every jittered triangle).
    deep = random_directions(rng, half) * (0.95 * rng.uniform(0, 1, (half, 1)) ** (1 / 3))
    # Just under the surface: a random point of a random triangle moved inwards by 1e-5..1e-3
    # radii along the face normal, so most rays leave within a few float32 ulps of an edge.
    tri = sphere.world[sphere.indices[rng.integers(0, len(sphere.indices), n - half)]]
    b = rng.uniform(0, 1, (n - half, 2))
    b = np.where(b.sum(axis=1, keepdims=True) > 1, 1 - b, b)
    p = tri[:, 0] + b[:, :1] * (tri[:, 1] - tri[:, 0]) + b[:, 1:] * (tri[:, 2] - tri[:, 0])
    inward = -unit(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]))
    depth = sphere.scale * 10 ** rng.uniform(-5, -3, (n - half, 1))
    origins = f32(np.concatenate([sphere.centre + sphere.scale * deep, p + depth * inward]))
    directions = f32(random_directions(rng, n))

    t, prim, inst = sphere.scene.intersect(origins, directions)
    escaped = ~np.isfinite(t)
    assert escaped.sum() == 0, (
        f"{escaped.sum()} of {n} rays from inside escaped the closed mesh, e.g. "
        + describe_misses(origins, directions, escaped)
    )
    assert np.all(t > 0)
    assert np.all((prim >= 0) & (prim < len(sphere.indices))) and np.all(inst == 0)
    # The hit lies on the sphere, not somewhere beyond it (a ray that slipped through the
    # first surface would report the far side, or nothing).
    hits = origins.astype(float) + t[:, None].astype(float) * directions.astype(float)
    r = np.linalg.norm(hits - sphere.centre, axis=1) / sphere.scale
    assert r.min() > MIN_RADIUS - 1e-4 and r.max() < MAX_RADIUS + 1e-4
    # The any-hit path must agree.
    assert sphere.scene.occluded(origins, directions).all()


@pytest.mark.parametrize("side", ["inside", "outside"])
@pytest.mark.parametrize("target", ["vertex", "edge"])
def test_rays_aimed_at_shared_edges_and_vertices_hit(
    sphere: PlacedSphere, target: str, side: str
) -> None:
    """Rays through the exact shared vertices and edge midpoints must hit one of the neighbours.

    This is the case the watertight test exists for: the ray passes within float rounding of
    the shared edge, and the two triangles must agree about which side of it the ray is on.
    """
    rng = np.random.default_rng(12)
    if target == "vertex":
        points = sphere.world
    else:
        e = unique_edges(sphere.indices)
        points = 0.5 * (sphere.world[e[:, 0]] + sphere.world[e[:, 1]])
    reps = 8
    targets = f32(np.repeat(points, reps, axis=0)).astype(float)
    radial = unit(targets - sphere.centre)
    if side == "inside":
        origins = sphere.centre + sphere.scale * 0.9 * random_directions(
            rng, len(targets)
        ) * rng.uniform(0, 1, (len(targets), 1))
        origins[::reps] = sphere.centre  # the exact centre, where sheared vertices are tiny
    else:
        # Within 40 degrees of the outward radial: every such line enters the solid at the
        # target (the jittered faces tilt by less than 50 degrees), so it cannot just graze it.
        away = cone_directions(rng, radial, 40)
        origins = targets + sphere.scale * rng.uniform(0.5, 3, (len(targets), 1)) * away
    origins = f32(origins)
    directions = f32(targets - origins.astype(float))  # t = 1 at the target

    t, prim, _ = sphere.scene.intersect(origins, directions)
    missed = ~np.isfinite(t)
    assert missed.sum() == 0, (
        f"{missed.sum()} of {len(t)} rays aimed at a shared {target} from {side} passed "
        "through the closed mesh, e.g. " + describe_misses(origins, directions, missed)
    )
    # The target lies on the surface, so the first hit can be no later than the target.
    assert t.max() <= 1 + 1e-3


@pytest.mark.parametrize(
    ("half_size", "tilt", "via"),
    [
        (1e-3, 0, "mesh"),
        (1.0, 0, "mesh"),
        (1e5, 0, "mesh"),
        (1.0, 31, "mesh"),
        (1e3, 31, "instance"),
        (1e5, 31, "mesh"),
    ],
)
def test_rays_aimed_at_a_quad_diagonal_hit(half_size: float, tilt: float, via: str) -> None:
    """A two-triangle quad has one shared edge; rays through it must hit one of the triangles.

    The case of a large ground plane seen from close by: a miss here shows up in images as a
    line of background along the diagonal.
    """
    rng = np.random.default_rng(13)
    s = half_size
    corners, indices = quad([(-s, -s, 0), (s, -s, 0), (s, s, 0), (-s, s, 0)])
    m = rotate((0.2, 1, 0.4), tilt)
    if via == "mesh":
        world = f32(apply(m, corners)).astype(float)
        scene = make_scene([(world, indices)], [(0, np.eye(4), 0)]).scene
    else:
        scene = make_scene([(corners, indices)], [(0, m, 0)]).scene
        world = apply(m, f32(corners).astype(float))
    n = 100_000
    a = rng.uniform(0.01, 0.99, (n, 1))
    targets = f32(world[0] * (1 - a) + world[2] * a).astype(float)
    normal = apply(m, [[0, 0, 1]])[0] - apply(m, [[0, 0, 0]])[0]
    # From both sides, never closer than 30 degrees to the plane.
    side = np.where(rng.uniform(size=(n, 1)) < 0.5, 1.0, -1.0)
    away = cone_directions(rng, np.broadcast_to(normal, (n, 3)) * side, 60)
    origins = f32(targets + s * rng.uniform(0.1, 2, (n, 1)) * away)
    directions = f32(targets - origins.astype(float))
    t, _, _ = scene.intersect(origins, directions)
    missed = ~np.isfinite(t)
    assert missed.sum() == 0, (
        f"{missed.sum()} of {n} rays aimed at the shared diagonal passed between the two "
        "triangles, e.g. " + describe_misses(origins, directions, missed)
    )
    assert np.abs(t - 1).max() < 1e-3


def test_axis_parallel_rays_on_the_low_face_of_a_bounding_box_are_not_culled() -> None:
    """Rays exactly along a quad's boundary edges, with zero direction components.

    The triangle test counts points on an edge as hits, so such a ray hits the quad whichever
    edge it runs along; the BVH box test must not cull it on the low side of the bounds only.
    """
    corners, indices = quad([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)])
    scene = make_scene([(corners, indices)], [(0, np.eye(4), 0)]).scene
    u = np.linspace(0.2, 0.8, 4)
    lines = {
        "x=0 (low)": np.stack([0 * u, u], 1),
        "x=1 (high)": np.stack([0 * u + 1, u], 1),
        "y=0 (low)": np.stack([u, 0 * u], 1),
        "y=1 (high)": np.stack([u, 0 * u + 1], 1),
    }
    result = {}
    for name, xy in lines.items():
        for dz in (-1.0, 1.0):
            o = f32(np.column_stack([xy, np.full(len(xy), -dz)]))
            d = f32(np.tile([0, 0, dz], (len(xy), 1)))
            t, _, _ = scene.intersect(o, d)
            result[f"{name}, dz={dz:+}"] = int(np.isfinite(t).sum())
    assert all(v == len(u) for v in result.values()), f"hits per boundary line: {result}"


# ----------------------------------------------------------------------------------------------
# 2. Re-intersection: spawned rays must not hit the surface they leave


def box_room_parts() -> list[tuple[tuple[np.ndarray, ...], int]]:
    """A closed room (inward box), a ceiling light, a block and a sphere; (mesh, material)."""
    sp, si = icosphere(3)
    light = quad(
        [(-0.25, 0.98, -0.25), (0.25, 0.98, -0.25), (0.25, 0.98, 0.25), (-0.25, 0.98, 0.25)]
    )
    return [
        (box(inward=True), 0),
        (light, 1),
        (box((0.2, -1, -0.3), (0.7, -0.4, 0.3)), 0),
        ((sp * 0.35 + [-0.4, -0.65, 0], si, vertex_normals(sp, si)), 0),
    ]


def placed_scene(
    parts: list[tuple[tuple[np.ndarray, ...], int]],
    materials: list,
    m: np.ndarray,
    via: str,
    look: tuple[float, float, float] = (0, -0.4, 0),
):
    """The same scene with every mesh either transformed into its coordinates or instanced."""
    meshes, instances = [], []
    for k, (mesh, material) in enumerate(parts):
        if via == "mesh":
            meshes.append((apply(m, mesh[0]), *mesh[1:]))
            instances.append((k, np.eye(4), material))
        else:
            meshes.append(mesh)
            instances.append((k, m, material))
    pos = apply(m, [[0, 0, 0.97]])[0]
    camera = (
        "pinhole",
        {"pos": tuple(pos), "lookAt": tuple(apply(m, [look])[0]), "up": (0, 1, 0), "fov": 70},
    )
    return make_scene(meshes, instances, materials, camera=camera).scene


BOX_MATERIALS = [("diffuse", {"color": (0.7, 0.7, 0.7)}), ("emitter", {"radiance": (8, 8, 8)})]


def test_closed_box_brightness_does_not_depend_on_scale() -> None:
    """A lit closed room at scales 1e-3..1e5 (and far from the origin) renders the same.

    Self-intersection (acne) makes bounce and shadow rays hit the surface they leave, which
    darkens the image; light leaking through walls or corners changes it too.
    """

    def mean_of(s: float, via: str) -> tuple[float, float]:
        m = compose(translate((2 * s, -s, 0.5 * s)), scale(s))
        r = render(
            placed_scene(box_room_parts(), BOX_MATERIALS, m, via), 48, 48, 32, max_depth=6, seed=5
        )
        assert r.nonfinite == 0 and np.isfinite(r.image).all()
        return r.mean_and_error()

    ref, ref_err = mean_of(1.0, "mesh")
    assert ref > 0.05  # the room is lit
    for s in (1e-3, 1.0, 1e5):
        for via in ("mesh", "instance"):
            mean, err = mean_of(s, via)
            # Same seed, so the renders are strongly correlated; the independent-error bound
            # is therefore generous, and a 1e-3 relative floor covers float noise.
            tol = 4 * np.hypot(err, ref_err) + 1e-3 * ref
            assert abs(mean - ref) <= tol, f"scale {s} via {via}: mean {mean} vs {ref} +- {tol}"


@pytest.mark.parametrize(
    "centre",
    [(1, -3, 0.5), (2, -1, 0.5), (3, -3, 3)],
    ids=["wall-on-plane-x=0", "ceiling-on-plane-y=0", "off-axis"],
)
@pytest.mark.parametrize("s", [1.0, 1e3, 1e5])
def test_instanced_room_matches_the_baked_room(s: float, centre: tuple[float, ...]) -> None:
    """The same room, scaled by s and moved to s * centre, baked into the mesh or instanced.

    Both trace the same paths (same seed) up to float rounding, so their means agree to far
    better than 1e-3. With some centres a wall lies in a world coordinate plane: its hit points
    have a coordinate near 0, while in object space the wall sits at +-1 where float32 rounding
    is 1e-7 * s in world units; the spawned ray's offset must cover that rounding.
    """
    m = compose(translate(np.multiply(centre, s)), scale(s))
    baked, instanced = (
        render(
            placed_scene(box_room_parts(), BOX_MATERIALS, m, via), 32, 32, 32, max_depth=6, seed=5
        ).image.mean()
        for via in ("mesh", "instance")
    )
    assert instanced == pytest.approx(baked, rel=1e-3)


@pytest.mark.parametrize("via", ["mesh", "instance"])
@pytest.mark.parametrize("tilt", [0, 23])
@pytest.mark.parametrize("half_size", [10.0, 1e3, 1e5])
def test_large_plane_near_the_origin_has_no_acne(half_size: float, tilt: float, via: str) -> None:
    """A diffuse plane of albedo 0.5 under a uniform environment of 1, seen from close by.

    Every camera sample is exactly 0.5 (one cosine-sampled bounce straight to the sky), so any
    pixel below 0.5 is a bounce ray that re-hit the plane it left. The plane is two triangles
    of half-size 10 to 1e5 and the camera looks at it within a unit of the origin: hit points
    are small while the triangle's vertices are huge. Its diagonal runs far from the view.
    """
    s = half_size
    corners, indices = quad([(-s, -s, 0), (s, -s, 0), (s, 3 * s, 0), (-s, 3 * s, 0)])
    m = rotate((1, 0.3, 0), tilt)
    pos, look = apply(m, [[0, 0, 1], [0.3, 0.2, 0]])
    camera = ("pinhole", {"pos": tuple(pos), "lookAt": tuple(look), "up": (0, 1, 0.1), "fov": 60})
    if via == "mesh":
        meshes, transform = [(apply(m, corners), indices)], np.eye(4)
    else:
        meshes, transform = [(corners, indices)], m
    scene = make_scene(
        meshes,
        [(0, transform, 0)],
        [("diffuse", {"color": (0.5, 0.5, 0.5)})],
        camera=camera,
        environment=(1, 1, 1),
    ).scene
    r = render(scene, 48, 48, 8, max_depth=4)
    image = r.image[..., 0]
    dark = image < 0.5 - 1e-4
    assert r.nonfinite == 0
    assert not dark.any(), (
        f"{dark.mean():.1%} of pixels are darker than 0.5 (min {image.min():.3f}): bounce rays "
        "re-hit the plane they left"
    )
    assert np.abs(image - 0.5).max() < 1e-4


def mirror_glass_parts() -> list[tuple[tuple[np.ndarray, ...], int]]:
    sp, si = icosphere(3)
    sn = vertex_normals(sp, si)
    floor = quad([(-0.9, -0.99, 0.9), (0.9, -0.99, 0.9), (0.9, -0.99, -0.9), (-0.9, -0.99, -0.9)])
    return box_room_parts()[:3] + [
        ((sp * 0.35 + [-0.4, -0.65, 0], si, sn), 2),  # glass
        ((sp * 0.25 + [0.45, -0.15, -0.2], si, sn), 3),  # mirror
        (floor, 3),  # mirror floor
    ]


MIRROR_GLASS_MATERIALS = BOX_MATERIALS + [
    ("glass", {"ior": 1.5}),
    ("perfectSpecular", {"color": (0.95, 0.95, 0.95)}),
]


@pytest.mark.parametrize("via", ["mesh", "instance"])
@pytest.mark.parametrize("offset", [1e2, 1e3, 1e4])
def test_mirror_and_glass_far_from_the_origin_match_the_origin(offset: float, via: str) -> None:
    """A unit-sized mirror and glass scene moved far from the origin renders like at the origin.

    Delta BSDFs re-spawn every path from the surface: an origin offset too small for the
    coordinates' magnitude shows up as dark speckles, one far larger than their rounding error
    (a sizeable fraction of the room) as light leaking past walls and contacts. At 1e4 float32
    still resolves the unit room to 2e-3 of its size, so the image should hardly change.
    """
    ref = render(
        placed_scene(mirror_glass_parts(), MIRROR_GLASS_MATERIALS, np.eye(4), "mesh"),
        48,
        48,
        32,
        seed=3,
    )
    m = translate((offset, -2 * offset, 0.5 * offset))
    r = render(
        placed_scene(mirror_glass_parts(), MIRROR_GLASS_MATERIALS, m, via), 48, 48, 32, seed=3
    )
    assert r.nonfinite == 0 and ref.nonfinite == 0
    (ma, ea), (mb, eb) = ref.mean_and_error(), r.mean_and_error()
    assert abs(mb - ma) <= 4 * np.hypot(ea, eb), f"mean {mb} vs {ma} at the origin"
    # Same seed: the two renders trace the same paths until rounding makes one diverge, and a
    # diverged path brightens a pixel as often as it darkens it. Acne only darkens.
    a, b = ref.image.mean(axis=2), r.image.mean(axis=2)
    dark, bright = (b < 0.5 * a - 1e-3).mean(), (b > 2 * a + 1e-3).mean()
    assert dark <= bright + 0.005, f"{dark:.1%} of pixels are dark speckles ({bright:.1%} bright)"


# ----------------------------------------------------------------------------------------------
# 3. Invalid rays and empty scenes


@pytest.fixture(scope="module")
def small_scene() -> object:
    return place_sphere("1", "mesh").scene


def test_nan_inf_and_zero_rays_miss(small_scene: object) -> None:
    nan, inf = np.nan, np.inf
    good_o, good_d = [1.0, 2.0, -5.0], [0.0, 0.0, 1.0]  # hits the sphere centred at (1, 2, 3)
    bad_origins = [
        [nan, 2, -5],
        [1, nan, -5],
        [1, 2, nan],
        [inf, 2, -5],
        [1, -inf, -5],
        [nan, nan, nan],
        [inf, inf, inf],
    ]
    bad_directions = [
        [nan, 0, 1],
        [0, nan, 1],
        [0, 0, nan],
        [0, 0, inf],
        [-inf, 0, 1],
        [0, 0, 0],
        [-0.0, -0.0, -0.0],
        [nan, nan, nan],
        [inf, -inf, inf],
    ]
    origins = [good_o] + bad_origins + [good_o] * len(bad_directions) + [good_o]
    directions = [good_d] + [good_d] * len(bad_origins) + bad_directions + [good_d]
    o, d = f32(origins), f32(directions)
    t, prim, inst = small_scene.intersect(o, d)
    bad = slice(1, len(o) - 1)
    assert np.isfinite(t[[0, -1]]).all(), "valid rays around the invalid ones must still hit"
    assert np.all(t[bad] == np.inf)
    assert np.all(prim[bad] == -1) and np.all(inst[bad] == -1)
    for tmax in (np.inf, 100.0):
        occ = small_scene.occluded(o, d, tmax)
        assert occ[0] and occ[-1] and not occ[bad].any()
    assert not small_scene.occluded(o, d, 0.0).any()  # nothing lies at t <= 0


def test_tiny_and_huge_directions_do_not_produce_nan(small_scene: object) -> None:
    # Valid but extreme: a denormal, a tiny and a huge direction toward the sphere.
    o = f32([[1, 2, -5]] * 3)
    d = f32([[0, 0, 1e-40], [0, 0, 1e-30], [0, 0, 1e30]])
    t, prim, _ = small_scene.intersect(o, d)
    assert not np.isnan(t).any()
    hit = np.isfinite(t)
    assert np.all(prim[hit] >= 0) and np.all(prim[~hit] == -1)
    # Where there is a hit, it is the near side of the sphere, about 7 units away.
    assert np.allclose(t[hit].astype(float) * d[hit, 2], 7, atol=0.05)


def test_empty_scene_intersects_and_renders() -> None:
    built = make_scene(environment=(0.25, 0.5, 1.0))
    assert built.scene.info()["triangles"] == 0
    o, d = f32([[0, 0, 0], [1, 2, 3]]), f32([[0, 0, 1], [-1, 0, 0]])
    t, prim, inst = built.scene.intersect(o, d)
    assert np.all(t == np.inf) and np.all(prim == -1) and np.all(inst == -1)
    assert not built.scene.occluded(o, d).any()
    t, prim, inst = built.scene.intersect(f32(np.zeros((0, 3))), f32(np.zeros((0, 3))))
    assert t.shape == prim.shape == inst.shape == (0,)
    r = render(built.scene, 8, 8, 2)
    assert r.nonfinite == 0
    assert np.allclose(r.image, [0.25, 0.5, 1.0])


def test_instance_of_a_mesh_with_no_triangles_does_not_break_the_scene() -> None:
    # Every triangle of the first mesh is degenerate, so its bounds are empty (+inf, -inf);
    # a rotated instance of it must not poison the top-level BVH for the other instance.
    degenerate = (np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0]]), np.array([[0, 1, 2], [0, 0, 1]]))
    built = make_scene(
        [degenerate, UNIT_SPHERE],
        [
            (0, rotate((1, 1, 0), 30), 0),
            (1, np.eye(4), 0),
            (0, compose(translate((5, 0, 0)), scale(2)), 0),
        ],
    )
    assert built.builder.mesh_dropped(built.mesh_ids[0]) == 2
    t, _, inst = built.scene.intersect(
        f32([[0, 0, -5], [0.1, 0.2, 0]]), f32([[0, 0, 1], [1, 0, 0]])
    )
    assert np.isfinite(t).all() and np.all(inst == 1)


# ----------------------------------------------------------------------------------------------
# 4. Degenerate, sliver and coincident triangles


def test_degenerate_triangles_are_dropped() -> None:
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [2, 0, 0], [0, 0, 0]])
    indices = np.array(
        [
            [0, 1, 2],
            [1, 3, 2],  # valid
            [0, 0, 1],
            [1, 2, 2],
            [3, 3, 3],  # repeated indices
            [0, 1, 4],  # collinear: zero area
            [0, 5, 1],  # vertices 0 and 5 coincide: zero area
        ]
    )
    built = make_scene([(positions, indices)], [(0, np.eye(4), 0)])
    assert built.builder.mesh_dropped(built.mesh_ids[0]) == 5
    assert built.scene.info()["unique_triangles"] == 2
    t, prim, _ = built.scene.intersect(
        f32([[0.25, 0.25, 1], [0.75, 0.75, 1], [1.5, 0, 1]]), f32([[0, 0, -1]] * 3)
    )
    assert np.allclose(t[:2], 1) and set(prim[:2]) == {0, 1}
    assert t[2] == np.inf


@pytest.mark.parametrize("thickness", [1e-7, 1e-9])
def test_sliver_triangles_intersect_without_nan(thickness: float) -> None:
    """Triangles of length 1 and height 1e-7 (and 1e-9): hit inside, miss outside, never NaN."""
    rng = np.random.default_rng(14)
    count = 64
    # Slivers along x at y = 0, stacked in z; the apex at (0.5, thickness) makes them thin.
    z = np.arange(count, dtype=float) * 0.01
    positions = np.concatenate(
        [np.column_stack([[0, 1, 0.5], [0, 0, thickness], [zi] * 3]) for zi in z]
    )
    indices = np.arange(3 * count).reshape(-1, 3)
    built = make_scene([(positions, indices)], [(0, np.eye(4), 0)])
    assert built.builder.mesh_dropped(built.mesh_ids[0]) == 0
    stored = f32(positions).astype(float).reshape(count, 3, 3)
    # Rays along -z from above the top sliver: at x within the middle, y inside or outside
    # the sliver's local height; each ray passes all slivers, so it hits the top one.
    n = 4000
    x = rng.uniform(0.3, 0.7, n)
    height = thickness * (1 - np.abs(x - 0.5) / 0.5)
    inside = rng.uniform(size=n) < 0.5
    y = np.where(inside, rng.uniform(0.1, 0.9, n), rng.uniform(1.1, 3, n)) * height
    o = f32(np.column_stack([x, y, np.full(n, z[-1] + 1)]))
    d = f32(np.tile([0, 0, -1], (n, 1)))
    # Recompute inside/outside from the stored float32 coordinates of the ray and sliver.
    apex_y = stored[-1, 2, 1]
    local = apex_y * (1 - np.abs(o[:, 0].astype(float) - 0.5) / 0.5)
    inside = o[:, 1] < 0.99 * local
    outside = o[:, 1] > 1.01 * local
    t, prim, _ = built.scene.intersect(o, d)
    assert not np.isnan(t).any()
    assert np.all(np.isfinite(t[inside])) and np.allclose(t[inside], 1, atol=1e-6)
    assert np.all(prim[inside] == count - 1)
    assert np.all(t[outside] == np.inf)
    # Random rays through the stack: finite or inf, never NaN, and consistent ids.
    o2 = f32(rng.uniform([-0.5, -0.5, -1], [1.5, 0.5, 2], (20_000, 3)))
    d2 = f32(random_directions(rng, 20_000))
    t2, p2, _ = built.scene.intersect(o2, d2)
    assert not np.isnan(t2).any() and np.all((p2 >= 0) == np.isfinite(t2))


def test_slivers_render_finite() -> None:
    # A fan of 2000 slivers around the origin (each ~3e-3 rad wide at radius 1, 1e-7 at the
    # hub) under a light: shading normals and offsets at the hub are computed from tiny edges.
    k = 2000
    phi = np.linspace(0, 2 * np.pi, k + 1)
    rim = np.column_stack([np.cos(phi), np.sin(phi), np.zeros(k + 1)])
    positions = np.concatenate([[[0, 0, 0]], rim])
    indices = np.column_stack([np.zeros(k), np.arange(1, k + 1), np.arange(2, k + 2)])
    light = quad([(-0.3, -0.3, 2), (-0.3, 0.3, 2), (0.3, 0.3, 2), (0.3, -0.3, 2)])
    scene = make_scene(
        [(positions, indices), light],
        [(0, np.eye(4), 0), (1, np.eye(4), 1)],
        [("diffuse", {}), ("emitter", {"radiance": (5, 5, 5)})],
        camera=(
            "orthographic",
            {"pos": (0, 0, 1), "lookAt": (0, 0, 0), "up": (0, 1, 0), "scale": 1e-5},
        ),
    ).scene
    for integrator in ("path", "simple"):
        r = render(scene, 16, 16, 8, integrator=integrator)
        assert r.nonfinite == 0 and np.isfinite(r.raw["radiance_sq"]).all()
        assert r.image.mean() > 0


def test_coincident_faces_render_finite() -> None:
    # Two identical quads on top of each other with different materials: every hit is a tie.
    corners, indices = quad([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)])
    light = quad([(-0.3, -0.3, 2), (-0.3, 0.3, 2), (0.3, 0.3, 2), (0.3, -0.3, 2)])
    built = make_scene(
        [(corners, indices), (corners.copy(), indices.copy()), light],
        [(0, np.eye(4), 0), (1, np.eye(4), 1), (0, np.eye(4), 2), (2, np.eye(4), 3)],
        [
            ("diffuse", {"color": (0.8, 0.1, 0.1)}),
            ("glass", {}),
            ("phong", {"exponent": 1e6}),
            ("emitter", {"radiance": (5, 5, 5)}),
        ],
        camera=("pinhole", {"pos": (0.2, -2, 2), "lookAt": (0, 0, 0), "up": (0, 0, 1)}),
        environment=(0.1, 0.1, 0.1),
    )
    t, _, _ = built.scene.intersect(f32([[0.1, 0.2, 1]]), f32([[0, 0, -1]]))
    assert t[0] == pytest.approx(1)
    for integrator in ("path", "simple"):
        r = render(built.scene, 24, 24, 8, integrator=integrator)
        assert r.nonfinite == 0 and np.isfinite(r.raw["radiance_sq"]).all()
        assert r.image.mean() > 0


# ----------------------------------------------------------------------------------------------
# 6. Agreement with a brute-force reference


@dataclass
class Reference:
    t: np.ndarray  # closest hit (inf: miss)
    tri: np.ndarray  # index of the closest triangle (-1: miss)
    second_t: np.ndarray  # the next hit along the ray (inf: none)
    ambiguous: np.ndarray  # the ray passes within edge_eps of an edge, or grazes a triangle


def reference_intersect(
    o: np.ndarray, d: np.ndarray, tris: np.ndarray, edge_eps: float
) -> Reference:
    """Closest hits by float64 Moeller-Trumbore against every triangle of `tris` (M, 3, 3).

    A bounding-sphere prefilter (line-to-centre distance, as matrix products) keeps this
    O(rays * triangles) pass cheap; only candidate pairs run the exact test.
    """
    n = len(o)
    centre = tris.mean(axis=1)
    radius = np.linalg.norm(tris - centre[:, None], axis=2).max(axis=1) * (1 + 1e-9) + edge_eps
    cc = np.einsum("ij,ij->i", centre, centre)
    du = unit(d)
    rays, cand = [], []
    for lo in range(0, n, 512):
        oc, dc = o[lo : lo + 512], du[lo : lo + 512]
        dist2 = oc @ centre.T
        dist2 *= -2
        dist2 += cc[None] + np.einsum("ij,ij->i", oc, oc)[:, None]
        along = dc @ centre.T
        along -= np.einsum("ij,ij->i", oc, dc)[:, None]
        dist2 -= along * along
        i, j = np.nonzero(dist2 <= radius[None] ** 2)
        rays.append(i + lo)
        cand.append(j)
    i, j = np.concatenate(rays), np.concatenate(cand)
    v0, v1, v2 = tris[j, 0], tris[j, 1], tris[j, 2]
    e1, e2 = v1 - v0, v2 - v0
    p = np.cross(d[i], e2)
    det = np.einsum("ij,ij->i", e1, p)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1 / det
        s = o[i] - v0
        u = np.einsum("ij,ij->i", s, p) * inv
        q = np.cross(s, e1)
        v = np.einsum("ij,ij->i", d[i], q) * inv
        t = np.einsum("ij,ij->i", e2, q) * inv
    lam = np.column_stack([1 - u - v, u, v])
    hit = (det != 0) & (lam >= 0).all(axis=1) & (t > 0)
    # Distance from the plane point to each edge line: |lambda_k| * (height onto edge k).
    area2 = np.linalg.norm(np.cross(e1, e2), axis=1)
    edge_len = np.column_stack(
        [np.linalg.norm(v2 - v1, axis=1), np.linalg.norm(e2, axis=1), np.linalg.norm(e1, axis=1)]
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        edge_dist = np.abs(lam) * (area2[:, None] / edge_len)
        cos = np.abs(det) / (np.linalg.norm(d[i], axis=1) * area2)
    # Within edge_eps of the boundary: near some edge, and not farther outside any edge.
    near = (
        (t > 0)
        & ((lam >= 0) | (edge_dist <= edge_eps)).all(axis=1)
        & (edge_dist.min(axis=1) <= edge_eps)
    )
    # A nearly parallel hit has an ill-conditioned t (error / cos), edge or not.
    grazing = hit & (cos < 1e-3)

    t_hit = np.where(hit, t, np.inf)
    order = np.lexsort((t_hit, i))  # by ray, then by t
    i_s, t_s, j_s = i[order], t_hit[order], j[order]
    first = np.ones(len(i_s), bool)
    first[1:] = i_s[1:] != i_s[:-1]
    best_t = np.full(n, np.inf)
    best_tri = np.full(n, -1)
    second = np.full(n, np.inf)
    fi = np.flatnonzero(first)
    best_t[i_s[fi]] = t_s[fi]
    best_tri[i_s[fi]] = np.where(np.isfinite(t_s[fi]), j_s[fi], -1)
    nxt = fi + 1
    ok = (nxt < len(i_s)) & (nxt < np.append(fi[1:], len(i_s)))
    second[i_s[fi[ok]]] = t_s[nxt[ok]]
    ambiguous = np.zeros(n, bool)
    np.logical_or.at(ambiguous, i, near | grazing)
    return Reference(best_t, best_tri, second, ambiguous)


def soup_rays(
    rng: np.random.Generator, tris: np.ndarray, n: int, margin: float
) -> tuple[np.ndarray, np.ndarray]:
    """Origins in the soup's bounding box grown by `margin`; half the rays aim at a random
    point of a random triangle (so they hit), the others go in random directions."""
    lo, hi = tris.min(axis=(0, 1)) - margin, tris.max(axis=(0, 1)) + margin
    k = n // 2
    pick = tris[rng.integers(0, len(tris), k)]
    b = rng.uniform(0, 1, (k, 2))
    b = np.where(b.sum(axis=1, keepdims=True) > 1, 1 - b, b)
    aim = pick[:, 0] + b[:, :1] * (pick[:, 1] - pick[:, 0]) + b[:, 1:] * (pick[:, 2] - pick[:, 0])
    o = rng.uniform(lo, hi, (n, 3))
    d = np.concatenate([unit(aim - o[:k]), random_directions(rng, n - k)])
    return f32(o), f32(d)


def check_against_reference(
    scene: object,
    world_tris: np.ndarray,
    tri_ids: np.ndarray,
    inst_ids: np.ndarray,
    o: np.ndarray,
    d: np.ndarray,
) -> None:
    extent = max(1.0, float(np.abs(world_tris).max()))
    ref = reference_intersect(o.astype(float), d.astype(float), world_tris, 1e-6 * extent)
    t, prim, inst = scene.intersect(o, d)
    hit, ref_hit = np.isfinite(t), np.isfinite(ref.t)
    assert 0.2 < ref_hit.mean() < 0.9, "the ray set should mix hits and misses"
    # 1e-4 relative, plus the float32 spacing of the coordinates for hits right next to the
    # origin, where a relative bound on t means nothing.
    with np.errstate(invalid="ignore"):
        t_bad = hit & ref_hit & (np.abs(t - ref.t) > 1e-4 * ref.t + 1e-6 * extent)
    wrong = (hit != ref_hit) | t_bad
    unexplained = wrong & ~ref.ambiguous
    assert not unexplained.any(), (
        f"{unexplained.sum()} rays disagree with the reference away from any edge: "
        f"native hit {hit[unexplained][:5]}, t {t[unexplained][:5]}, "
        f"reference t {ref.t[unexplained][:5]}"
    )
    assert wrong.mean() < 1e-3
    # Where the closest hit is unambiguous, the same triangle of the same instance was found.
    clear = hit & ref_hit & ~ref.ambiguous & (ref.second_t > ref.t * (1 + 1e-3))
    expected = ref.tri[clear]
    assert np.array_equal(prim[clear], tri_ids[expected])
    assert np.array_equal(inst[clear], inst_ids[expected])


SOUP = triangle_soup(10_000, size=0.03, seed=21)


def test_matches_reference_identity_instance() -> None:
    positions, indices = SOUP
    scene = make_scene([(positions, indices)], [(0, np.eye(4), 0)]).scene
    world = f32(positions).astype(float)[indices]
    o, d = soup_rays(np.random.default_rng(22), world, 10_000, 0.5)
    ids = np.arange(len(indices))
    check_against_reference(scene, world, ids, np.zeros_like(ids), o, d)


def test_matches_reference_transformed_instance() -> None:
    positions, indices = SOUP
    m = compose(translate((0.5, -1.0, 2.0)), rotate((1, 2, 3), 40), scale((0.5, 2.0, 1.3)))
    scene = make_scene([(positions, indices)], [(0, m, 0)]).scene
    world = apply(m, f32(positions).astype(float))[indices]
    o, d = soup_rays(np.random.default_rng(23), world, 10_000, 0.5)
    ids = np.arange(len(indices))
    check_against_reference(scene, world, ids, np.zeros_like(ids), o, d)


def test_matches_reference_hundred_instances() -> None:
    positions, indices = triangle_soup(200, size=0.05, seed=24, extent=0.5)
    rng = np.random.default_rng(25)
    transforms = [
        compose(
            translate(rng.uniform(-3, 3, 3)),
            rotate(rng.normal(size=3), rng.uniform(0, 360)),
            scale(rng.uniform(0.5, 1.5)),
        )
        for _ in range(100)
    ]
    scene = make_scene([(positions, indices)], [(0, m, 0) for m in transforms]).scene
    stored = f32(positions).astype(float)
    world = np.concatenate([apply(m, stored)[indices] for m in transforms])
    tri_ids = np.tile(np.arange(len(indices)), len(transforms))
    inst_ids = np.repeat(np.arange(len(transforms)), len(indices))
    o, d = soup_rays(rng, world, 10_000, 1.0)
    check_against_reference(scene, world, tri_ids, inst_ids, o, d)

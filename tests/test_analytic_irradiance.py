"""A diffuse plane under a small area light: the rendered direct lighting matches Lambert's
closed-form irradiance of a polygon, pixel by pixel (not just "looks right")."""

import numpy as np
from analytic_scenes import quads_to_triangles
from scipy import stats

from fiiray import _native

ALBEDO = 0.5
RADIANCE = 10.0
LIGHT = np.array([[-0.15, -0.1, 1.0], [0.15, -0.1, 1.0], [0.15, 0.1, 1.0], [-0.15, 0.1, 1.0]])
RES, SCALE = 32, 1.5  # orthographic view of [-1.5, 1.5]^2 from above


def polygon_irradiance(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Irradiance at points (n, 3) on the plane z = 0 (normal +z) from a Lambertian polygon of
    unit radiance: E = 1/2 sum_i angle_i (n . unit(u_i x u_(i+1))) (Lambert 1760)."""
    u = polygon[None, :, :] - points[:, None, :]
    u /= np.linalg.norm(u, axis=2, keepdims=True)
    v = np.roll(u, -1, axis=1)
    angle = np.arccos(np.clip(np.sum(u * v, axis=2), -1, 1))
    c = np.cross(u, v)
    c /= np.linalg.norm(c, axis=2, keepdims=True)
    return np.abs(0.5 * np.sum(angle * c[:, :, 2], axis=1))


def scene() -> _native.Scene:
    b = _native.SceneBuilder()
    plane = np.array([[-5, -5, 0], [5, -5, 0], [5, 5, 0], [-5, 5, 0]], np.float32)
    quad = quads_to_triangles([(0, 1, 2, 3)]).astype(np.uint32)
    b.add_instance(
        b.add_mesh(plane, quad), np.eye(4), b.add_material("diffuse", {"color": (ALBEDO,) * 3})
    )
    # Wound clockwise seen from above: the light faces down, onto the plane.
    light = b.add_mesh(
        LIGHT.astype(np.float32), quads_to_triangles([(0, 3, 2, 1)]).astype(np.uint32)
    )
    b.add_instance(light, np.eye(4), b.add_material("emitter", {"radiance": (RADIANCE,) * 3}))
    b.set_camera(
        "orthographic", {"pos": (0, 0, 3), "lookAt": (0, 0, 0), "up": (0, 1, 0), "scale": SCALE}
    )
    return b.build()


def expected_image() -> np.ndarray:
    """Pixel averages of rho/pi E over each pixel's footprint (16 x 16 points per pixel)."""
    sub = 16
    offsets = (np.arange(sub) + 0.5) / sub
    px = (np.arange(RES)[:, None] + offsets[None, :]).ravel() / RES
    x = (2 * px - 1) * SCALE
    y = (1 - 2 * px) * SCALE  # row 0 is the top of the image, +y
    xx, yy = np.meshgrid(x, y)
    points = np.stack([xx.ravel(), yy.ravel(), np.zeros(xx.size)], axis=1)
    e = polygon_irradiance(points, LIGHT).reshape(RES, sub, RES, sub).mean(axis=(1, 3))
    return ALBEDO / np.pi * RADIANCE * e


def test_direct_lighting_matches_lamberts_polygon_irradiance() -> None:
    s = scene()
    spp = 256
    settings = {
        "width": RES,
        "height": RES,
        "max_depth": 2,
        "filter": "box",
        "sampler": "independent",
    }
    b = _native.render_chunk(s, settings, (0, 0, RES, RES), (0, spp), seed=11)
    n = b["weight"]
    mean = b["radiance"][..., 0] / n
    var = np.maximum(b["radiance_sq"][..., 0] / n - mean**2, 0) / n
    expected = expected_image()
    # Pixels whose footprint overlaps the light see its dark back, not the plane: left out.
    edges = (2 * np.arange(RES + 1) / RES - 1) * SCALE
    x_overlap = (edges[1:] > LIGHT[:, 0].min()) & (edges[:-1] < LIGHT[:, 0].max())
    y_edges = -edges  # row 0 is the top (+y)
    y_overlap = (y_edges[:-1] > LIGHT[:, 1].min()) & (y_edges[1:] < LIGHT[:, 1].max())
    seen = ~(y_overlap[:, None] & x_overlap[None, :])
    assert 0 < (~seen).sum() <= 20
    z = (mean[seen] - expected[seen]) / np.sqrt(var[seen] + 1e-20)
    p = 2 * stats.norm.sf(np.abs(z))
    assert p.min() > 1 - (1 - 0.01) ** (1 / z.size), np.abs(z).max()
    assert abs(mean[seen].sum() / expected[seen].sum() - 1) < 0.003

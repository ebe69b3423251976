"""Extremes of geometry, in every precision variant: grazing rays, degenerate and needle
triangles, rays through the shared edges and vertices of closed meshes (cracks)."""
import numpy as np
import pytest

from rcddk.encode import camera_basis, pixel_geometry
from rcddk.scene import Light, Material

from .ext_helpers import HARDWARE, VARIANTS, icosphere, look, quad, render

AMBIENT_ONLY = [Light(position=(0, 0, 10), ambient=(1, 1, 1), diffuse=(0, 0, 0))]
GREY = {0: Material((0.5, 0.5, 0.5), (0, 0, 0), (0, 0, 0))}
GREEN = (0.0, 1.0, 0.0)


def is_background(img):
    return (img[..., 1] == 255) & (img[..., 0] == 0) & (img[..., 2] == 0)


def pixel_rays(cam, w, h):
    """Unit directions of the primary rays of every pixel (h, w, 3), float64."""
    right, up, back = camera_basis(cam)
    g = pixel_geometry(cam, w, h)
    xs = g["start_x"] + np.arange(w) * g["pixel_size_x"]
    ys = g["start_y"] + np.arange(h) * g["pixel_size_y"]
    X, Y = np.meshgrid(xs, ys)
    d = X[..., None] * right - Y[..., None] * up - cam.near * back
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


@pytest.mark.parametrize("variant", VARIANTS)
def test_grazing_rays_on_a_floor(variant):
    """Bound: camera 0.01 above a floor 2e4 wide, looking along it: every pixel row whose ray
    meets the floor within 0.9 of its extent (up to 2.5 degrees from grazing, 0.2 to 9000
    units away) is floor in every pixel, and every row above the horizon is background."""
    w, h = 32, 64
    cam = look((0, 0.01, 0), (0, 0.01, -1), w, h, fov_y=5.0)
    tris = quad((0, 0, -1e4), (1e4, 0, 0), (0, 0, 1e4))
    img, _ = render(variant, tris, w, h, cam, materials=GREY, lights=AMBIENT_ONLY, shadow=False,
                    background=GREEN)
    d = pixel_rays(cam, w, h)[:, w // 2]
    dist = np.where(d[:, 1] < 0, 0.01 / np.maximum(-d[:, 1], 1e-30), np.inf)
    floor_rows = dist < 0.9 * 1e4
    assert floor_rows.sum() >= h // 2 - 2
    assert (img[floor_rows, :, 0] == 128).all()
    assert is_background(img[d[:, 1] > 0]).all()


@pytest.mark.parametrize("variant", VARIANTS)
def test_edge_on_triangle_covers_at_most_one_column(variant):
    """Bound: a large quad in a plane through the eye (every ray in it grazes it at 0
    degrees) covers at most one pixel column; the frame has no NaN (no device error)."""
    w, h = 33, 24
    cam = look((0, 0, 3), (0, 0, 0), w, h)
    tris = quad((0, 0, -1), (0, 2, 0), (0, 0, 2))         # the plane x = 0 holds the eye
    img, _ = render(variant, tris, w, h, cam, materials=GREY, lights=AMBIENT_ONLY, shadow=False,
                    background=GREEN)
    cols = np.flatnonzero((~is_background(img)).any(axis=0))
    assert cols.size <= 1 and (cols.size == 0 or cols[0] == w // 2)


def sphere_scene():
    return icosphere(2, (0, 0, 0), 1.0)


@pytest.mark.parametrize("variant", VARIANTS)
def test_degenerate_triangles_change_nothing(variant):
    """Bound: 300 zero-area triangles (collinear points, two or three equal vertices) strewn in
    front of, inside and behind a sphere leave its image unchanged, pixel for pixel."""
    rng = np.random.default_rng(7)
    w, h = 48, 48
    cam = look((0, 0, 3), (0, 0, 0), w, h)
    base = sphere_scene()
    p = rng.uniform(-1.5, 1.5, (300, 3))
    q = rng.uniform(-1.5, 1.5, (300, 3))
    s = rng.uniform(-1, 2, (300, 1))
    degen = np.stack([p, q, p + s * (q - p)], axis=1)            # collinear
    degen[100:200, 1] = degen[100:200, 0]                          # two equal vertices
    degen[200:, 1] = degen[200:, 2] = degen[200:, 0]               # a point
    ref, _ = render(variant, base, w, h, cam, materials=GREY, lights=AMBIENT_ONLY, background=GREEN)
    img, _ = render(variant, np.concatenate([base, degen]), w, h, cam, materials=GREY,
                    lights=AMBIENT_ONLY, background=GREEN)
    assert np.array_equal(img, ref)


@pytest.mark.parametrize("variant", VARIANTS)
def test_needle_triangles(variant):
    """Bound: needles 1.8 units long and 1e-4 wide at their base (aspect 1.8e4, a few percent
    of a pixel), their axes on rows of pixel centres: every variant shows at least 90% of
    the pixel centres along each axis (the apex pixels may be lost; measured: f32 and f64
    100%, f24 at least 97.7%, f24x 90.9% -- the f24 records of a needle have coefficients of
    1e4 whose truncation the error correction must absorb)."""
    w, h = 64, 16
    cam = look((0, 0, 3), (0, 0, 0), w, h, fov_y=12.0)
    d = pixel_rays(cam, w, h)
    rows = [3, 8, 12]
    tris, spans = [], []
    for r in rows:
        y = 3 * d[r, 0, 1] / -d[r, 0, 2]                             # the row's ray at z = 0
        tris.append([[-0.9, y, 0], [0.9, y + 5e-5, 0], [0.9, y - 5e-5, 0]])
        x = 3 * d[r, :, 0] / -d[r, :, 2]
        spans.append((x > -0.85) & (x < 0.85))
    img, _ = render(variant, np.array(tris), w, h, cam, materials=GREY, lights=AMBIENT_ONLY,
                    shadow=False, background=GREEN)
    shown = [(~is_background(img[r]))[span].mean() for r, span in zip(rows, spans, strict=True)]
    assert min(shown) >= 0.9, shown


def inscribed_rays(cam, w, h, center, radius):
    """Pixels whose ray meets the sphere (center, radius)."""
    d = pixel_rays(cam, w, h)
    oc = np.asarray(cam.eye, float) - np.asarray(center, float)
    b = d @ oc
    return b * b - (oc @ oc - radius ** 2) > 0


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("eye", [(0, 0, 3.0), (0.3, 0.2, 2.5), (1e-3, 2.0, 1e-3)])
def test_closed_sphere_has_no_cracks(variant, eye):
    """Bound: a closed icosphere (1280 triangles) in front of a green background: no pixel
    whose ray meets its inscribed sphere shows the background."""
    w = h = 96
    tris = icosphere(3, (0, 0, 0), 1.0)
    n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    r_in = np.abs(np.einsum("ij,ij->i", n / np.linalg.norm(n, axis=1)[:, None], tris[:, 0])).min()
    cam = look(eye, (0, 0, 0), w, h, fov_y=60.0)
    img, _ = render(variant, tris, w, h, cam, materials=GREY, lights=AMBIENT_ONLY, shadow=False,
                    background=GREEN)
    inside = inscribed_rays(cam, w, h, (0, 0, 0), 0.999 * r_in)
    assert inside.sum() > 1000
    assert (is_background(img) & inside).sum() == 0


def ray_grid(cam, w, h, depth, offset, step=2):
    """A grid mesh whose vertices lie on the primary rays of every other pixel at ``depth``:
    every pixel's ray goes through a vertex or the middle of an edge (horizontal, vertical
    or diagonal); closed into a box by five more faces behind it."""
    right, up, back = camera_basis(cam)
    g = pixel_geometry(cam, w, h)
    xs = g["start_x"] + np.arange(0, w + 1, step) * g["pixel_size_x"]
    ys = g["start_y"] + np.arange(0, h + 1, step) * g["pixel_size_y"]
    X, Y = np.meshgrid(xs, ys)
    d = X[..., None] * right - Y[..., None] * up - cam.near * back
    P = np.asarray(cam.eye) + d * (depth / cam.near)
    a, b, c, e = P[:-1, :-1], P[:-1, 1:], P[1:, 1:], P[1:, :-1]
    front = np.concatenate([np.stack([a, b, c], 2).reshape(-1, 3, 3),
                            np.stack([a, c, e], 2).reshape(-1, 3, 3)])
    return front


CRACKS_HW_MAX = {0.0: 0.0, 100.0: 0.03, 1e3: 0.35}
"""Largest share of crack pixels accepted from the hardware variants (measured f24 / f24x:
0 / 0 at the origin, 0.3% / 1.6% at 100, 19% / 24% at 1000): documented below."""


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("offset", [0.0, 100.0, 1e3])
def test_rays_through_shared_edges_and_vertices(variant, offset):
    """Bound: a grid of 2048 triangles whose vertices sit on the primary rays of every other
    pixel, so that every ray passes exactly through a shared vertex or edge: no background
    pixel inside the grid (cracks) in f32 and f64, at the origin, 100 and 1000 units from it.
    The device's error correction (units/traversal.py) widens each barycentric test by the
    error bound of its terms, which closes the cracks that a fixed tolerance leaves; it is
    capped at the emulator's uncorrected tolerance 0.008. The hardware variants hold the Wald
    coefficients of these 0.03-unit triangles in f24: at 100 units bd is about 7e3 and its
    truncation alone moves an edge by about 0.1 in barycentric terms, beyond the cap, so
    rays exactly on an edge can miss both triangles (hardware behaviour of the f24 records):
    none at the origin, held to CRACKS_HW_MAX further out."""
    w = h = 64
    o = np.array([offset, 0.7 * offset, -0.3 * offset])
    cam = look(o, o + (0.05, 0.02, -1), w, h, fov_y=40.0)
    tris = ray_grid(cam, w, h, 2.0, o)
    img, _ = render(variant, tris, w, h, cam, materials=GREY, lights=AMBIENT_ONLY, shadow=False,
                    background=GREEN)
    cracks = is_background(img)[1:-1, 1:-1].mean()
    if variant in HARDWARE:
        assert cracks <= CRACKS_HW_MAX[offset], cracks
    else:
        assert cracks == 0, cracks

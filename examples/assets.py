"""The guide's assets, made by the project: the sphere and Earth meshes and the textures.

The vendor samples load ``sphere.h`` / ``earth.h`` (a 16-stack, 32-slice UV sphere of
2880 vertices, poles on the x axis) and BMP files from ``./scenedata``. Nothing is
downloaded here: the meshes are generated with the same stacks, slices, vertex order,
texture coordinates and angle-weighted smooth normals as the guide's data (the test
compares them with the team's ``../shared/scenedata/guide_*.npz`` where that folder sits
beside the checkout), and the textures are procedural images whose orientation can be
seen in a render:

* ``checker_f``: a two-colour checker with a large asymmetric "F" (mirror images and upside
  down uploads show at once);
* ``earth_map``: an equirectangular Earth-like map, oceans, continent blobs, ice caps, a
  yellow prime meridian
  (u = 0.5) and a red "N" in the north every 90 degrees of longitude;
* ``galaxy_map``: a dark sky with stars and a nebula, brighter towards the upper left;
* ``cube_faces``: six coloured faces, each with its digit 1..6 and an "F" (appendix B names
  the first two Blender and Coffeematic).

Images are (H, W, 3) uint8 with row 0 at the **top**, as they are looked at. The guide's
BMP loader hands rcTexImage2D the rows bottom first (t = 0 is the first row), so the
examples upload ``bmp_rows(image)``. Everything is deterministic (fixed seeds).
"""
from __future__ import annotations

import functools

import numpy as np

# --- meshes -------------------------------------------------------------------------

SPHERE_STACKS, SPHERE_SLICES = 16, 32  # the guide's sphere.h / earth.h: 2880 vertices
NOISE = 1e-9
"""Below this a unit normal's component is rounding noise (float32 would keep ~1e-18)."""


@functools.lru_cache(maxsize=None)
def _uv_sphere(stacks: int, slices: int):
    """Vertex table of the guide's sphere (see ``uv_sphere``), cached and read-only."""
    rows = []  # (stack, slice, is_pole) per vertex, in the guide's order
    for i in range(stacks):
        for j in range(slices):
            if i == 0:
                rows += [(0, j, 1), (1, j, 0), (1, j + 1, 0)]
            elif i == stacks - 1:
                rows += [(stacks, j, 1), (i, j + 1, 0), (i, j, 0)]
            else:
                rows += [(i, j, 0), (i + 1, j, 0), (i + 1, j + 1, 0),
                         (i, j, 0), (i + 1, j + 1, 0), (i, j + 1, 0)]
    st, sl, pole = (np.array(c) for c in zip(*rows, strict=True))
    theta = st * np.pi / stacks
    phi = sl * 2 * np.pi / slices
    s = np.sin(theta)
    pos = np.stack([-np.cos(theta), s * np.sin(phi), s * np.cos(phi)], axis=1)
    u = np.where(pole == 1, (sl + 0.5) / slices, sl / slices)
    uv = np.stack([u, 1.0 - st / stacks], axis=1)
    # smooth normals: angle-weighted face normals summed over the vertices that share a
    # position (poles are one vertex; slice ``slices`` is slice 0)
    key = np.where((st == 0) | (st == stacks), st * (slices + 1), st * (slices + 1) + sl % slices)
    tri = pos.reshape(-1, 3, 3)
    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    fn /= np.linalg.norm(fn, axis=1, keepdims=True)
    acc = np.zeros(((stacks + 1) * (slices + 1), 3))
    for c in range(3):
        a = tri[:, (c + 1) % 3] - tri[:, c]
        b = tri[:, (c + 2) % 3] - tri[:, c]
        cosang = np.einsum("ij,ij->i", a, b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
        np.add.at(acc, key.reshape(-1, 3)[:, c], fn * np.arccos(np.clip(cosang, -1, 1))[:, None])
    nrm = acc[key]
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    # components that are 0 on paper come out as float64 rounding noise (~1e-18) whose
    # value depends on numpy's SIMD paths (its AVX-512 arccos differs from libm's in the last
    # bit), which made the golden streams' vertex data CPU-dependent: they are 0
    nrm[np.abs(nrm) < NOISE] = 0.0
    out = tuple(np.ascontiguousarray(a, dtype=np.float32) for a in (pos, nrm, uv))
    for a in out:
        a.setflags(write=False)
    return out


def uv_sphere(stacks: int = SPHERE_STACKS, slices: int = SPHERE_SLICES):
    """(vertices (N, 3), normals (N, 3), texcoords (N, 2)) float32 of a unit UV sphere.

    Triangles listed as in the guide's ``earth.h``: poles on the x axis (north = -x, where
    v = 1), slice angle measured from +z towards +y, one triangle per slice at the poles
    and two per slice elsewhere, counter-clockwise seen from outside; u = slice / slices
    (the pole vertex at the slice's middle), v = 1 - stack / stacks. With 16 stacks and
    32 slices: 960 triangles, 2880 vertices.
    """
    return tuple(a.copy() for a in _uv_sphere(stacks, slices))


def sphere_mesh():
    """The guide's ``sphere.h``: (g_SphereVertices, g_SphereNormals)."""
    v, n, _ = uv_sphere()
    return v, n


def earth_mesh():
    """The guide's ``earth.h``: (g_EarthVertices, g_EarthNormals, g_EarthTexCoords)."""
    return uv_sphere()


# --- images -------------------------------------------------------------------------

# a 5x7 block font for the marks painted into the textures (no font files, no versions)
GLYPHS = {
    "F": ["#####", "#....", "#....", "####.", "#....", "#....", "#...."],
    "N": ["#...#", "##..#", "##..#", "#.#.#", "#..##", "#..##", "#...#"],
    "1": ["..#..", ".##..", "..#..", "..#..", "..#..", "..#..", ".###."],
    "2": [".###.", "#...#", "....#", "...#.", "..#..", ".#...", "#####"],
    "3": ["####.", "....#", "....#", ".###.", "....#", "....#", "####."],
    "4": ["...#.", "..##.", ".#.#.", "#..#.", "#####", "...#.", "...#."],
    "5": ["#####", "#....", "####.", "....#", "....#", "#...#", ".###."],
    "6": [".###.", "#....", "#....", "####.", "#...#", "#...#", ".###."],
}


def glyph_mask(ch: str, scale: int) -> np.ndarray:
    """(7*scale, 5*scale) bool mask of a glyph."""
    g = np.array([[c == "#" for c in row] for row in GLYPHS[ch]])
    return np.kron(g, np.ones((scale, scale), dtype=bool)).astype(bool)


def stamp(img: np.ndarray, ch: str, top: int, left: int, scale: int, color) -> None:
    """Paint glyph ``ch`` into ``img`` with its top-left corner at (top, left)."""
    m = glyph_mask(ch, scale)
    h = min(m.shape[0], img.shape[0] - top)
    w = min(m.shape[1], img.shape[1] - left)
    region = img[top:top + h, left:left + w]
    region[m[:h, :w]] = color


def bmp_rows(image: np.ndarray) -> np.ndarray:
    """Rows bottom first, as the guide's DIBImageLoad hands them to rcTexImage2D."""
    return np.ascontiguousarray(image[::-1])


def checker_f(size: int = 128, cells: int = 8, colors=((240, 240, 240), (40, 90, 200)),
              mark=(230, 30, 30)) -> np.ndarray:
    """A checker of ``cells`` x ``cells`` with a big red "F" in the middle (top-down)."""
    y, x = np.mgrid[0:size, 0:size]
    c = ((x * cells // size + y * cells // size) % 2).astype(bool)
    img = np.empty((size, size, 3), np.uint8)
    img[~c], img[c] = colors[0], colors[1]
    scale = max(1, size // 10)
    gh, gw = 7 * scale, 5 * scale
    stamp(img, "F", (size - gh) // 2, (size - gw) // 2, scale, mark)
    return img


def _blob_field(h: int, w: int, rng: np.random.Generator, n: int, radii) -> np.ndarray:
    """Sum of Gaussian blobs on an equirectangular grid (wrapping in longitude)."""
    lat = (0.5 - (np.arange(h) + 0.5) / h)[:, None] * np.pi           # +pi/2 at the top row
    lon = ((np.arange(w) + 0.5) / w * 2 - 1)[None, :] * np.pi
    field = np.zeros((h, w))
    for _ in range(n):
        la0 = rng.uniform(-1.1, 1.2)
        lo0 = rng.uniform(-np.pi, np.pi)
        r = rng.uniform(*radii)
        amp = rng.uniform(0.6, 1.2)
        dlon = np.angle(np.exp(1j * (lon - lo0)))
        d2 = (lat - la0) ** 2 + (dlon * np.cos(lat)) ** 2
        field += amp * np.exp(-d2 / (2 * r * r))
    return field


@functools.lru_cache(maxsize=None)
def earth_map(width: int = 512, height: int = 256, seed: int = 3) -> np.ndarray:
    """An Earth-like equirectangular map (top = north): oceans, continents, ice, marks.

    Cached and read-only, as the meshes are: its 56 blobs took 0.13 s, paid by every run of
    the Earth and light-rotation examples (the guide's programs load the BMP per run)."""
    rng = np.random.default_rng(seed)
    land = _blob_field(height, width, rng, 16, (0.12, 0.32))
    land += 0.3 * _blob_field(height, width, rng, 40, (0.05, 0.12))
    y = (np.arange(height) + 0.5) / height
    lat = (0.5 - y)[:, None] * np.pi * np.ones((1, width))
    thr = np.quantile(land, 0.68)  # about a third of the map is land
    is_land = land > thr
    img = np.empty((height, width, 3), np.float64)
    depth = np.clip((thr - land) / thr, 0, 1)
    img[...] = np.stack([10 + 20 * (1 - depth), 40 + 60 * (1 - depth), 110 + 80 * (1 - depth)], -1)
    green = np.clip((land - thr) / (land.max() - thr), 0, 1)
    landc = np.stack([60 + 120 * green, 140 - 30 * green, 50 + 20 * green], -1)  # green to brown
    img[is_land] = landc[is_land]
    ice = np.abs(lat) > np.radians(72)
    img[ice] = (235, 240, 245)
    img = img.astype(np.uint8)
    meridian = np.zeros((height, width), bool)
    meridian[:, width // 2 - 1:width // 2 + 1] = True
    img[meridian & ~ice] = (250, 220, 40)  # the prime meridian (u = 0.5), up to the ice
    scale = max(2, height // 64)
    for k in range(4):  # a red "N" in the north every 90 degrees of longitude
        stamp(img, "N", height // 5, (2 * k + 1) * width // 8 - 5 * scale // 2, scale, (220, 20, 20))
    img.flags.writeable = False
    return img


@functools.lru_cache(maxsize=None)
def galaxy_map(width: int = 512, height: int = 256, seed: int = 7) -> np.ndarray:
    """A starfield with a violet nebula, brighter towards the upper left (top-down); cached
    and read-only like ``earth_map``."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:height, 0:width] / np.array([height, width])[:, None, None]
    glow = np.exp(-(((x - 0.3) / 0.35) ** 2 + ((y - 0.35) / 0.25) ** 2))
    img = np.stack([8 + 70 * glow, 6 + 25 * glow, 20 + 90 * glow], -1)
    n = width * height // 60
    sy, sx = rng.integers(0, height, n), rng.integers(0, width, n)
    b = rng.uniform(120, 255, n)
    img[sy, sx] = np.stack([b, b, np.minimum(255, b + 20)], -1)
    out = np.clip(img, 0, 255).astype(np.uint8)
    out.flags.writeable = False
    return out


CUBE_FACE_COLORS = ((200, 60, 50), (60, 160, 70), (50, 90, 200), (220, 180, 40), (160, 70, 180),
                    (40, 170, 180))
CUBE_FACE_NAMES = ("Blender", "Coffeematic", "Toaster", "Kettle", "Mixer", "Grinder")


def cube_face(index: int, size: int = 64) -> np.ndarray:
    """Face ``index`` (0..5): its colour, a light inset frame, its digit and a small "F".

    The outermost rows and columns keep the face colour: a quad whose texture coordinates
    all lie on an edge of the image (the guide's indexed cube has four) shows that colour.
    """
    img = np.empty((size, size, 3), np.uint8)
    img[...] = CUBE_FACE_COLORS[index]
    b, w = max(1, size // 32), max(1, size // 32)
    img[b:b + w, b:-b] = img[-b - w:-b, b:-b] = 250
    img[b:-b, b:b + w] = img[b:-b, -b - w:-b] = 250
    scale = max(1, size // 12)
    stamp(img, str(index + 1), size // 6, size // 6, scale, (255, 255, 255))
    stamp(img, "F", size - size // 6 - 7 * max(1, scale // 2), size - size // 6 - 5 * max(1, scale // 2),
          max(1, scale // 2), (20, 20, 20))
    return img


def cube_faces(size: int = 64) -> list[np.ndarray]:
    return [cube_face(i, size) for i in range(6)]

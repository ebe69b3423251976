"""examples.view_mesh draws mesh files: a unit cube written as OBJ (by hand, two materials),
PLY (face colours), STL and GLB (trimesh's exporters) covers the pixels its projection
covers.

The expectation is independent of the renderer: the eight corners projected through the
pinhole camera that rcuPerspective / rcuLookAt describe (gluLookAt basis, image plane at the
near distance, pixel (i, j) sampled at its centre (i + 1/2, j + 1/2) from the top-left
corner, as the driver places the rays), their convex hull,
and every pixel more than MARGIN pixels inside it must show the mesh, every pixel more than
MARGIN outside it the background.
"""
from __future__ import annotations

import math
import sys

import numpy as np
import pytest

trimesh = pytest.importorskip("trimesh", reason="trimesh is the optional extra rcsdk[mesh]")

from examples import view_mesh  # noqa: E402
from examples.view_mesh import ViewMesh  # noqa: E402

W, H = 96, 64
MARGIN = 1.5  # pixels: the sampling position within a pixel and the edges' f24 rounding

CORNERS = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
# the 12 triangles of the cube, counter-clockwise from outside, in pairs: x-, x+, y-, y+, z-, z+
FACES = np.array([[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4],
                  [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]])
TOP = np.isin(np.arange(12), [6, 7])  # the first frame's camera sees the top and the front


def write_obj(folder) -> str:
    """A cube with per-face normals and two materials (red: the top, blue: the rest)."""
    (folder / "cube.mtl").write_text("newmtl red\nKa 0.9 0.1 0.1\nKd 0.9 0.1 0.1\n"
                                     "newmtl blue\nKa 0.1 0.2 0.9\nKd 0.1 0.2 0.9\n")
    lines = ["mtllib cube.mtl"] + [f"v {x} {y} {z}" for x, y, z in CORNERS]
    for f in FACES:
        a, b, c = CORNERS[f]
        n = np.cross(b - a, c - a)
        lines.append("vn %g %g %g" % tuple(n / np.linalg.norm(n)))
    for i, f in enumerate(FACES):
        lines.append("usemtl " + ("red" if TOP[i] else "blue"))
        lines.append("f " + " ".join(f"{v + 1}//{i + 1}" for v in f))
    path = folder / "cube.obj"
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def write_textured_obj(folder) -> str:
    """The cube with texture coordinates and an MTL whose map_Kd is a red and white checker."""
    from PIL import Image
    k = np.arange(64) // 8
    checker = np.where(((k[:, None] + k[None, :]) % 2 == 0)[..., None],
                       np.uint8([220, 30, 30]), np.uint8([240, 240, 240])).astype(np.uint8)
    Image.fromarray(checker).save(folder / "checker.png")
    (folder / "tex.mtl").write_text("newmtl checker\nKa 1 1 1\nKd 1 1 1\nmap_Kd checker.png\n")
    lines = ["mtllib tex.mtl", "usemtl checker"] + [f"v {x} {y} {z}" for x, y, z in CORNERS]
    lines += ["vt 0 0", "vt 1 0", "vt 0 1", "vt 1 1"]
    for i, f in enumerate(FACES):
        uv = (1, 2, 3) if i % 2 == 0 else (2, 4, 3)
        lines.append("f " + " ".join(f"{v + 1}/{t}" for v, t in zip(f, uv, strict=True)))
    path = folder / "textured.obj"
    path.write_text("\n".join(lines) + "\n")
    return str(path)


RED, GREEN = [230, 40, 30, 255], [40, 220, 60, 255]


def write_with_trimesh(folder, ext: str) -> str:
    """PLY / STL: one mesh with face colours, red top, green sides (STL keeps none); GLB: a
    scene of two meshes (the top, the rest), each with its own PBR material."""
    path = folder / f"cube.{ext}"
    if ext == "glb":
        from trimesh.visual.material import PBRMaterial
        halves = [trimesh.Trimesh(CORNERS, FACES[m], process=False) for m in (TOP, ~TOP)]
        for mesh, rgba in zip(halves, (RED, GREEN), strict=True):
            mesh.visual = trimesh.visual.TextureVisuals(material=PBRMaterial(baseColorFactor=rgba))
        scene = trimesh.Scene(halves)
        data = scene.export(file_type="glb", include_normals=False)
    else:
        mesh = trimesh.Trimesh(CORNERS, FACES, process=False)
        mesh.visual.face_colors = np.where(TOP[:, None], RED, GREEN)
        data = mesh.export(file_type=ext)
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    return str(path)


def project(points, eye, centre, up, fovy, width, height) -> np.ndarray:
    """Pixel coordinates (column, row from the top) of world points (gluLookAt + pinhole)."""
    f = centre - eye
    f = f / np.linalg.norm(f)
    s = np.cross(f, up)
    s = s / np.linalg.norm(s)
    u = np.cross(s, f)
    v = points - eye
    depth = v @ f
    half_h = math.tan(math.radians(fovy) / 2)
    half_w = half_h * width / height
    x = (v @ s) / depth / half_w
    y = (v @ u) / depth / half_h
    return np.stack([(x + 1) / 2 * width, (1 - y) / 2 * height], axis=1)


def hull(points) -> np.ndarray:
    """Convex hull (monotone chain), counter-clockwise in (column, row) coordinates."""
    pts = sorted(map(tuple, points))

    def half(seq):
        out = []
        for p in seq:
            while len(out) >= 2:
                (ax, ay), (bx, by) = np.subtract(out[-1], out[-2]), np.subtract(p, out[-2])
                if ax * by - ay * bx > 0:
                    break
                out.pop()
            out.append(p)
        return out[:-1]
    return np.array(half(pts) + half(pts[::-1]))


def signed_distance(poly, width, height) -> np.ndarray:
    """Per pixel sample: the distance inside the convex polygon (negative outside)."""
    jj, ii = np.mgrid[0:height, 0:width].astype(np.float64) + 0.5
    d = np.full((height, width), np.inf)
    for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        e = b - a
        n = np.array([-e[1], e[0]]) / np.linalg.norm(e)  # inward for counter-clockwise
        d = np.minimum(d, (ii - a[0]) * n[0] + (jj - a[1]) * n[1])
    return d


def render(path: str) -> np.ndarray:
    app = ViewMesh(path, width=W, height=H)
    log = app.run(frames=1, out_dir=None, log=lambda msg: None)
    return log.frames[0].image.astype(np.int16)


def expected_cover(path: str) -> np.ndarray:
    app = ViewMesh(path, width=W, height=H)
    eye = view_mesh.orbit_eye(app.centre, app.radius, 0, W / H)
    corners = project(CORNERS, eye, app.centre, np.array([0.0, 1.0, 0.0]), view_mesh.FOVY, W, H)
    return signed_distance(hull(corners), W, H)


def check_silhouette(image: np.ndarray, dist: np.ndarray) -> np.ndarray:
    bg = np.round(np.array(view_mesh.BACKGROUND) * 255)
    is_bg = np.abs(image - bg).max(axis=-1) <= 2
    inside, outside = dist > MARGIN, dist < -MARGIN
    assert inside.sum() > 0.1 * W * H  # the cube fills a good part of the view
    assert not is_bg[inside].any(), f"{is_bg[inside].sum()} background pixels inside the cube"
    assert is_bg[outside].all(), f"{(~is_bg[outside]).sum()} mesh pixels outside the cube"
    return inside


def test_bounds_centred():
    parts = [view_mesh.Part(CORNERS + 3.0, FACES)]
    centre, radius = view_mesh.bounding_sphere(parts)
    assert np.allclose(centre, 3.0) and radius == pytest.approx(math.sqrt(3) / 2)


def test_obj_two_materials(tmp_path):
    path = write_obj(tmp_path)
    assert len(view_mesh.load_parts(path)) == 2
    img = render(path)
    inside = check_silhouette(img, expected_cover(path))
    px = img[inside]
    red = (px[:, 0] > px[:, 1] + 40) & (px[:, 0] > px[:, 2] + 40)
    blue = (px[:, 2] > px[:, 0] + 40) & (px[:, 2] > px[:, 1] + 20)
    assert red.any() and blue.any(), "each of the file's materials shows"
    assert (red | blue).mean() > 0.9


def test_obj_texture(tmp_path):
    path = write_textured_obj(tmp_path)
    (part,) = view_mesh.load_parts(path)
    assert part.uv is not None and part.image is not None and part.image.shape == (64, 64, 3)
    img = render(path)
    px = img[check_silhouette(img, expected_cover(path))]
    red = (px[:, 0] > px[:, 1] + 40) & (px[:, 0] > px[:, 2] + 40)
    grey = np.abs(px - px.mean(axis=1, keepdims=True)).max(axis=1) < 12
    assert red.mean() > 0.15 and grey.mean() > 0.15, "both checker colours show"


@pytest.mark.parametrize("ext", ["ply", "stl", "glb"])
def test_trimesh_formats(tmp_path, ext):
    path = write_with_trimesh(tmp_path, ext)
    img = render(path)
    inside = check_silhouette(img, expected_cover(path))
    if ext != "stl":  # STL holds no colours
        px = img[inside]
        red = (px[:, 0] > px[:, 1] + 40) & (px[:, 0] > px[:, 2] + 40)
        green = (px[:, 1] > px[:, 0] + 40) & (px[:, 1] > px[:, 2] + 40)
        assert red.any() and green.any(), "the face colours show"


def test_command_line_writes_frames(tmp_path):
    path = write_obj(tmp_path)
    out = tmp_path / "out"
    run = ViewMesh.main([path, "--frames", "2", "--size", "48x32", "--out", str(out), "--quiet"])
    assert [f.index for f in run.frames] == [0, 1]
    assert sorted(p.name for p in out.iterdir()) == ["view_mesh_0.png", "view_mesh_1.png"]
    # the camera moved between the frames
    assert not np.array_equal(run.frames[0].image, run.frames[1].image)


def test_unreadable_file_is_a_clear_exit(tmp_path):
    bad = tmp_path / "bad.obj"
    bad.write_text("this is not a mesh\n")
    with pytest.raises(SystemExit, match="bad.obj"):
        ViewMesh.main([str(bad), "--frames", "1", "--no-png", "--quiet"])
    with pytest.raises(SystemExit, match="no such file"):
        ViewMesh.main([str(tmp_path / "missing.stl"), "--frames", "1", "--no-png"])


def test_missing_trimesh_names_the_extra(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "trimesh", None)  # import trimesh raises ImportError
    with pytest.raises(SystemExit, match=r"rcsdk\[mesh\]"):
        view_mesh.load_parts(write_obj(tmp_path))

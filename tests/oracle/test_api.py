"""rcapi against Mesa's OpenGL ES 1.1 (the oracle in gles1.py).

Matrices: random sequences of transforms, load / mult and push / pop give the modelview
glGetFloatv gives (relative difference <= 1e-6).

Geometry: random client arrays of every vertex type (BYTE, SHORT, FIXED, FLOAT), sizes 2..4,
strides and interleaving, every index type, strips, fans and quads (split in two triangles
for ES, which has no quads): the world-space triangles rcapi hands to the driver, projected
with rcapi's camera by a numpy rasteriser sampling pixel centres (not the device: this
tests the API layer), cover the pixels Mesa rasterises at 400x240, IoU >= 0.999 per scene.

If the oracle cannot start, these tests fail with the reason; they never skip.
"""
from __future__ import annotations


import numpy as np
import pytest

from . import gles1 as g

from rcapi import *  # noqa: E402,F401,F403
from rcapi import Context  # noqa: E402
from rcddk.encode import camera_basis  # noqa: E402

W, H = 400, 240
GL_TRIANGLES, GL_TRIANGLE_STRIP, GL_TRIANGLE_FAN = 4, 5, 6
GL_BYTE, GL_UNSIGNED_BYTE, GL_SHORT, GL_UNSIGNED_SHORT, GL_FLOAT, GL_FIXED = \
    0x1400, 0x1401, 0x1402, 0x1403, 0x1406, 0x140C
_oracle: list = []


def oracle() -> g.Gles1Oracle:
    if not _oracle:
        try:
            _oracle.append(g.Gles1Oracle(W, H))
        except g.OracleUnavailable as exc:
            _oracle.append(exc)
    o = _oracle[0]
    if isinstance(o, g.OracleUnavailable):
        pytest.fail(f"GLES 1.1 oracle unavailable: {o.reason}", pytrace=False)
    return o


def teardown_module(module):
    for o in _oracle:
        if isinstance(o, g.Gles1Oracle):
            o.close()
    _oracle.clear()


def f32(rng, lo, hi, n=None):
    if n:
        return np.float32(rng.uniform(lo, hi, n)).astype(np.float64)
    return float(np.float32(rng.uniform(lo, hi)))


def random_ops(rng, n_ops: int, with_stack=True):
    ops, depth = [], 1
    for _ in range(n_ops):
        k = rng.integers(0, 7 if with_stack else 5)
        if k == 0:
            ops.append(("translate", *f32(rng, -3, 3, 3)))
        elif k == 1:
            axis = f32(rng, -1, 1, 3)
            if np.linalg.norm(axis) < 0.1:
                axis = np.array([0.0, 0.0, 1.0])
            ops.append(("rotate", f32(rng, -180, 180), *axis))
        elif k == 2:
            ops.append(("scale", *(f32(rng, 0.5, 2, 3) * rng.choice([-1, 1], 3))))
        elif k == 3:
            m = np.eye(4)
            m[:3, :3] += f32(rng, -0.3, 0.3, 9).reshape(3, 3)
            m[:3, 3] = f32(rng, -2, 2, 3)
            ops.append(("load" if rng.random() < 0.3 else "mult", g.pack_matrix(m)))
        elif k == 4:
            ops.append(("load_identity",) if rng.random() < 0.2 else ("translate", 0.0, 0.0, 0.0))
        elif k == 5 and depth < 32:
            ops.append(("push",))
            depth += 1
        elif k == 6 and depth > 1:
            ops.append(("pop",))
            depth -= 1
    return ops


def apply_ops(ops) -> None:
    """The same operations through rcapi, on the current matrix mode."""
    for op in ops:
        name, a = op[0], op[1:]
        if name == "translate":
            rcTranslatef(*a)
        elif name == "rotate":
            rcRotatef(*a)
        elif name == "scale":
            rcScalef(*a)
        elif name == "load":
            rcLoadMatrixf(np.float32(a[0]))
        elif name == "mult":
            rcMultMatrixf(np.float32(a[0]))
        elif name == "load_identity":
            rcLoadIdentity()
        elif name == "push":
            rcPushMatrix()
        elif name == "pop":
            rcPopMatrix()


@pytest.mark.parametrize("seed", range(40))
def test_modelview_matches_mesa(seed):
    rng = np.random.default_rng(seed)
    ops = random_ops(rng, int(rng.integers(1, 14)))
    want = oracle().modelview_after(ops)
    with Context(8, 8, render=False):
        apply_ops(ops)
        assert rcGetError() == RC_NO_ERROR
        got = rcGetFloatv(RC_MODELVIEW_MATRIX).astype(np.float64).reshape(4, 4).T
    rel = np.max(np.abs(got - want)) / max(np.max(np.abs(want)), 1.0)
    assert rel <= 1e-6, f"ops {ops}: relative difference {rel:.2e}\n{got}\n{want}"


# geometry

def rasterise(tris, cam, width: int, height: int) -> np.ndarray:
    """(H, W) bool: pixel centres inside the pinhole projection of any triangle."""
    right, up, back = camera_basis(cam)
    eye = np.asarray(cam.eye, np.float64)
    d = tris.vertices.astype(np.float64) - eye
    depth = -(d @ back)
    x = d @ right * cam.near / depth
    y = d @ up * cam.near / depth
    # pixel coordinates, origin top-left, pixel centres at + 0.5
    px = (x + cam.view_width / 2) / cam.view_width * width
    py = (cam.view_height / 2 - y) / cam.view_height * height
    out = np.zeros((height, width), bool)
    for (x0, x1, x2), (y0, y1, y2), dz in zip(px, py, depth, strict=True):
        if np.any(dz <= 0):
            raise AssertionError("test geometry must lie in front of the camera")
        lo_x, hi_x = max(int(np.floor(min(x0, x1, x2))), 0), min(int(np.ceil(max(x0, x1, x2))), width)
        lo_y, hi_y = max(int(np.floor(min(y0, y1, y2))), 0), min(int(np.ceil(max(y0, y1, y2))), height)
        if lo_x >= hi_x or lo_y >= hi_y:
            continue
        X, Y = np.meshgrid(np.arange(lo_x, hi_x) + 0.5, np.arange(lo_y, hi_y) + 0.5)
        e0 = (x1 - x0) * (Y - y0) - (y1 - y0) * (X - x0)
        e1 = (x2 - x1) * (Y - y1) - (y2 - y1) * (X - x1)
        e2 = (x0 - x2) * (Y - y2) - (y0 - y2) * (X - x2)
        inside = ((e0 >= 0) & (e1 >= 0) & (e2 >= 0)) | ((e0 <= 0) & (e1 <= 0) & (e2 <= 0))
        out[lo_y:hi_y, lo_x:hi_x] |= inside
    return out


TYPES = {RC_FLOAT: ("<f4", 1.0), RC_FIXED: ("<i4", 65536.0), RC_SHORT: ("<i2", 100.0),
         RC_BYTE: ("i1", 25.0)}
INDEX = {RC_UNSIGNED_BYTE: ("u1", GL_UNSIGNED_BYTE), RC_BYTE: ("u1", GL_UNSIGNED_BYTE),
         RC_UNSIGNED_SHORT: ("<u2", GL_UNSIGNED_SHORT), RC_SHORT: ("<u2", GL_UNSIGNED_SHORT),
         RC_UNSIGNED_INT: ("<u4", GL_UNSIGNED_SHORT), RC_INT: ("<u4", GL_UNSIGNED_SHORT)}


def random_draw(rng, mode: int, vtype: int, index_type: int | None):
    """(our draw description, the oracle's draw dict)."""
    dtype, scale = TYPES[vtype]
    size = int(rng.integers(2, 5)) if vtype == RC_FLOAT else int(rng.choice([2, 3]))
    n = int(rng.integers(4, 10)) if mode != RC_QUADS else 4 * int(rng.integers(1, 3))
    # object-space points: a loose blob so that strips and fans stay large
    centre = rng.uniform(-1, 1, 2)
    ang = np.sort(rng.uniform(0, 2 * np.pi, n)) if mode in (RC_TRIANGLE_FAN, RC_QUADS) else \
        rng.uniform(0, 2 * np.pi, n)
    rad = rng.uniform(0.6, 1.4, n)
    pts = np.stack([centre[0] + rad * np.cos(ang), centre[1] + rad * np.sin(ang),
                    rng.uniform(-0.5, 0.5, n), rng.uniform(0.7, 1.5, n)], axis=1)
    if size < 4:
        pts[:, 3] = 1.0
    if size == 2:
        pts[:, 2] = 0.0
    vals = pts[:, :size].copy()
    if size == 4:
        vals[:, :3] *= vals[:, 3:4]       # homogeneous: the same point after the divide
    raw_vals = np.round(vals * scale) if vtype != RC_FLOAT else vals
    item = np.dtype(dtype).itemsize
    lead = int(rng.integers(0, 3)) * 4                        # interleaved: data before
    stride = 0 if rng.random() < 0.3 else size * item + int(rng.integers(0, 4)) * 4
    step = stride or size * item
    buf = np.frombuffer(rng.bytes(lead + step * n + 8), np.uint8).copy()   # junk around
    for i in range(n):
        o = lead + i * step
        buf[o:o + size * item] = np.frombuffer(raw_vals[i].astype(dtype).tobytes(), np.uint8)
    vbytes = buf[lead:]
    ops = [("translate", 0.0, 0.0, -6.0), ("rotate", float(rng.uniform(-40, 40)), 0.0, 1.0, 0.0),
           ("rotate", float(np.float32(rng.uniform(-180, 180))), 0.0, 0.0, 1.0),
           ("scale", *(f32(rng, 2.0, 3.0, 3) / (1.0 if vtype == RC_FIXED else scale))), ("push",),
           ("translate", *f32(rng, -0.3, 0.3, 3)), ("pop",)]
    gl_mode = {RC_TRIANGLES: GL_TRIANGLES, RC_TRIANGLE_STRIP: GL_TRIANGLE_STRIP,
               RC_TRIANGLE_FAN: GL_TRIANGLE_FAN, RC_QUADS: GL_TRIANGLES}[mode]
    ours = dict(mode=mode, vtype=vtype, size=size, stride=stride, vbytes=vbytes, ops=ops)
    theirs = dict(mode=gl_mode, vertices=vbytes.tobytes(), size=size, type=vtype, stride=stride,
                  modelview=ops)
    if index_type is not None or mode == RC_QUADS:
        order = rng.permutation(n) if mode == RC_TRIANGLES else np.arange(n)
        ours_idx = order
        if mode == RC_QUADS:
            q = ours_idx.reshape(-1, 4)
            gl_idx = np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]], axis=1).ravel()
        else:
            gl_idx = ours_idx
        it = index_type if index_type is not None else RC_UNSIGNED_SHORT
        ours.update(indices=ours_idx.astype(INDEX[it][0]).tobytes(), index_type=it, count=n)
        theirs.update(indices=gl_idx.astype("<u2" if INDEX[it][1] == GL_UNSIGNED_SHORT else "u1").tobytes(),
                      index_type=INDEX[it][1], count=len(gl_idx))
    else:
        ours["count"] = theirs["count"] = n
    return ours, theirs


def draw_ours(d) -> None:
    rcMatrixMode(RC_MODELVIEW)
    rcLoadIdentity()
    apply_ops(d["ops"])
    rcEnableClientState(RC_VERTEX_ARRAY)
    rcVertexPointer(d["size"], d["vtype"], d["stride"], d["vbytes"])
    if "indices" in d:
        rcDrawElements(d["mode"], d["count"], d["index_type"], d["indices"])
    else:
        rcDrawArrays(d["mode"], 0, d["count"])


SCENES = [(seed, mode, vtype, it) for seed, (mode, vtype, it) in enumerate(
    (m, t, i) for m in (RC_TRIANGLES, RC_TRIANGLE_STRIP, RC_TRIANGLE_FAN, RC_QUADS)
    for t in TYPES for i in (None, RC_UNSIGNED_BYTE, RC_SHORT, RC_UNSIGNED_INT)
    if not (m == RC_QUADS and i is None))]


@pytest.mark.parametrize("seed,mode,vtype,index_type", SCENES)
def test_coverage_matches_mesa(seed, mode, vtype, index_type):
    rng = np.random.default_rng(1000 + seed)
    draws = [random_draw(rng, mode, vtype, index_type) for _ in range(int(rng.integers(2, 5)))]
    cam = dict(eye=(0.0, 0.5, 0.0), center=(0.0, 0.0, -6.0), up=(0.0, 1.0, 0.0), fovy=50.0,
               near=0.5, far=100.0)
    want = oracle().coverage([t for _, t in draws], cam)
    with Context(W, H, render=False) as ctx:
        rcViewport(0, 0, W, H)
        rcuPerspective(cam["fovy"], W / H, cam["near"], cam["far"])
        rcuLookAt(*cam["eye"], *cam["center"], *cam["up"])
        for ours, _ in draws:
            draw_ours(ours)
        rcFinish()
        assert rcGetError() == RC_NO_ERROR
        got = rasterise(ctx.last_frame.triangles, ctx.last_frame.camera, W, H)
    union = np.count_nonzero(got | want)
    assert union > 2000, "scene too small to say anything"
    iou = np.count_nonzero(got & want) / union
    assert iou >= 0.999, f"IoU {iou:.5f}: {np.count_nonzero(got & ~want)} pixels only ours, " \
                         f"{np.count_nonzero(want & ~got)} only Mesa's"

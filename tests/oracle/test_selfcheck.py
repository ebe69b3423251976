"""The GLES 1.1 oracle is real: its answers match independent numpy maths.

If the oracle cannot start, every test here FAILS with the reason (never
skips): a missing oracle must not pass CI silently.
"""

from __future__ import annotations


import numpy as np
import pytest

from . import gles1 as g

W, H = 64, 48
_oracles: dict = {}


def oracle(target: str = "auto") -> g.Gles1Oracle:
    """One oracle per target for the module; pytest.fail with the reason."""
    got = _oracles.get(target)
    if got is None:
        try:
            got = g.Gles1Oracle(W, H, target=target)
        except g.OracleUnavailable as exc:
            got = exc
        _oracles[target] = got
    if isinstance(got, g.OracleUnavailable):
        pytest.fail(f"GLES 1.1 oracle unavailable ({target}): {got.reason}",
                    pytrace=False)
    return got


def teardown_module(module):
    for o in _oracles.values():
        if isinstance(o, g.Gles1Oracle):
            o.close()
    _oracles.clear()


# ---------------------------------------------------------------------------
# independent references
# ---------------------------------------------------------------------------
def ref_translate(x, y, z):
    m = np.identity(4)
    m[:3, 3] = (x, y, z)
    return m


def ref_scale(x, y, z):
    return np.diag([x, y, z, 1.0])


def ref_rotate(angle, x, y, z):
    a = np.array([x, y, z], dtype=np.float64)
    a /= np.linalg.norm(a)
    t = np.radians(angle)
    c, s = np.cos(t), np.sin(t)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    m = np.identity(4)
    m[:3, :3] = c * np.identity(3) + (1 - c) * np.outer(a, a) + s * k
    return m


def ref_from_m16(m16):
    # GL column-major 16 -> math orientation
    return np.asarray(m16, dtype=np.float64).reshape(4, 4).T


def ref_modelview(ops):
    """Numpy model of the GL matrix stack; float32-rounded inputs as GL sees."""
    def f32(v):
        return [float(np.float32(x)) for x in v]
    stack = [np.identity(4)]
    for op in ops:
        name, args = op[0], op[1:]
        if name == "load_identity":
            stack[-1] = np.identity(4)
        elif name == "translate":
            stack[-1] = stack[-1] @ ref_translate(*f32(args))
        elif name == "scale":
            stack[-1] = stack[-1] @ ref_scale(*f32(args))
        elif name == "rotate":
            stack[-1] = stack[-1] @ ref_rotate(*f32(args))
        elif name == "load":
            stack[-1] = ref_from_m16(f32(args[0]))
        elif name == "mult":
            stack[-1] = stack[-1] @ ref_from_m16(f32(args[0]))
        elif name == "push":
            stack.append(stack[-1].copy())
        elif name == "pop":
            stack.pop()
    return stack[-1]


def random_ops(rng, n):
    ops, depth = [], 1
    for _ in range(n):
        kind = rng.choice(["translate", "rotate", "scale", "load", "mult",
                           "push", "pop", "load_identity"],
                          p=[.2, .22, .15, .05, .12, .12, .1, .04])
        if kind == "pop" and depth == 1:
            kind = "push"
        if kind == "push" and depth >= 16:  # ES 1.1 guarantees 16
            kind = "pop"
        if kind == "translate":
            ops.append(("translate", *rng.uniform(-5, 5, 3)))
        elif kind == "rotate":
            axis = rng.normal(size=3)
            ops.append(("rotate", rng.uniform(-360, 360), *axis))
        elif kind == "scale":
            ops.append(("scale", *(rng.uniform(0.5, 2, 3) * rng.choice([-1, 1], 3))))
        elif kind in ("load", "mult"):
            q, _ = np.linalg.qr(rng.normal(size=(4, 4)))
            m = q * rng.uniform(0.5, 2)
            ops.append((kind, g.pack_matrix(m)))
        else:
            ops.append((kind,))
            depth += {"push": 1, "pop": -1}.get(kind, 0)
    return ops


def analytic_coverage(tris_world, proj, mv, w, h):
    """Pixel-centre inside test of window-space triangles, plus each pixel
    centre's distance to the nearest triangle edge. Rows top to bottom."""
    xs = np.arange(w) + 0.5
    ys = np.arange(h) + 0.5
    px, py = np.meshgrid(xs, ys)  # py bottom-up here
    inside = np.zeros((h, w), bool)
    dist = np.full((h, w), np.inf)
    for tri in tris_world:
        v = np.c_[np.asarray(tri, np.float64), np.ones(3)] @ (proj @ mv).T
        assert np.all(v[:, 3] > 0), "analytic reference needs w > 0"
        ndc = v[:, :3] / v[:, 3:4]
        win = np.c_[(ndc[:, 0] + 1) * w / 2, (ndc[:, 1] + 1) * h / 2]
        e = []
        for i in range(3):
            a, b = win[i], win[(i + 1) % 3]
            e.append((b[0] - a[0]) * (py - a[1]) - (b[1] - a[1]) * (px - a[0]))
            # distance to the segment a-b
            ab = b - a
            t = np.clip(((px - a[0]) * ab[0] + (py - a[1]) * ab[1]) / max(ab @ ab, 1e-30), 0, 1)
            d = np.hypot(px - (a[0] + t * ab[0]), py - (a[1] + t * ab[1]))
            dist = np.minimum(dist, d)
        e = np.array(e)
        inside |= np.all(e > 0, axis=0) | np.all(e < 0, axis=0)
    return inside[::-1], dist[::-1]


def assert_coverage_matches(got, tris, camera, mv_ops, label):
    proj = g.camera_projection(camera, W, H)
    mv = ref_modelview(mv_ops)
    want, dist = analytic_coverage(tris, proj, mv, W, H)
    assert got.shape == (H, W) and got.dtype == bool
    n = want.sum()
    assert 0.03 * W * H < n < 0.97 * W * H, f"{label}: degenerate reference ({n} px)"
    diff = got != want
    far = diff & (dist > 1.0)
    assert not far.any(), (
        f"{label}: {far.sum()} pixels differ more than 1 px from an edge "
        f"(first at row/col {np.argwhere(far)[0]}); {diff.sum()} differ in all")
    # the near-edge slack must stay a thin rim, not hide a wrong shape
    assert diff.sum() <= 0.05 * n + 4, f"{label}: {diff.sum()} edge pixels differ"


# ---------------------------------------------------------------------------
# tests
# ---------------------------------------------------------------------------
def test_context_is_mesa_gles11_on_software_rasteriser():
    o = oracle()
    info = o.info
    assert info["gl_version"].startswith("OpenGL ES-CM 1.1"), info
    assert any(k in info["gl_renderer"].lower() for k in ("llvmpipe", "softpipe")), info


TRI = np.array([[-1.5, -1.0, 0.0], [1.25, -0.5, 0.5], [0.25, 1.5, -0.5]])
CAMERAS = {
    "fovy": dict(eye=(0.5, 0.8, 4.0), center=(0.0, 0.0, 0.0), up=(0.1, 1.0, 0.0),
                 fovy=55.0, near=0.5, far=20.0),
    "frustum": dict(eye=(-1.0, 0.5, 3.5), center=(0.2, 0.1, 0.0), up=(0.0, 1.0, 0.2),
                    frustum=(-0.45, 0.35, -0.3, 0.32, 1.0, 30.0)),
}


def _encode(verts, gltype, scale):
    """Vertices as GL would read them, and the float values they stand for."""
    v = np.asarray(verts, np.float64)
    if gltype == g.GL_FLOAT:
        a = v.astype(np.float32)
        return a.tobytes(), a.astype(np.float64)
    if gltype == g.GL_FIXED:
        a = np.round(v * 65536).astype(np.int32)
        return a.tobytes(), a / 65536.0
    dt = {g.GL_BYTE: np.int8, g.GL_SHORT: np.int16}[gltype]
    a = np.round(v * scale).astype(dt)  # the modelview scales back by 1/scale
    return a.tobytes(), a.astype(np.float64)


@pytest.mark.parametrize("cam", sorted(CAMERAS))
@pytest.mark.parametrize("gltype,scale", [(g.GL_FLOAT, 1), (g.GL_FIXED, 1),
                                          (g.GL_SHORT, 1000), (g.GL_BYTE, 50)],
                         ids=["float", "fixed", "short", "byte"])
def test_triangle_coverage_matches_analytic_mask(cam, gltype, scale):
    o = oracle()
    data, verts = _encode(TRI, gltype, scale)
    ops = [("translate", 0.1, -0.05, 0.2), ("rotate", 20.0, 0.2, 1.0, 0.3),
           ("scale", 1.0 / scale, 1.0 / scale, 1.0 / scale)]
    got = o.coverage([dict(mode=g.GL_TRIANGLES, vertices=data, type=gltype,
                           count=3, modelview=ops)], CAMERAS[cam])
    assert_coverage_matches(got, [verts], CAMERAS[cam], ops, f"{cam}/{gltype:#x}")


def test_strip_fan_indexed_and_strided_draws_match_analytic_mask():
    o = oracle()
    cam = CAMERAS["fovy"]
    # a strip of 4 vertices (2 triangles), left; a fan of 5 (3 triangles), right
    strip = np.array([[-2.2, -1.0, 0], [-1.6, -1.2, 0], [-2.0, 0.6, 0], [-1.2, 0.3, 0]])
    fan = np.array([[1.0, 0.0, 0], [1.8, -0.8, 0], [2.0, 0.0, 0], [1.7, 0.9, 0], [0.9, 1.1, 0]])
    # strided float vertices with junk padding; the strip draws from first=1
    padded = np.zeros((5, 5), np.float32)
    padded[1:, :3] = strip
    padded[:, 3:] = 1e30  # junk GL must skip
    # an indexed triangle list (unsigned byte) and a fan through unsigned shorts
    quad = np.array([[-0.5, -1.5, 0.2], [0.5, -1.5, 0.2], [0.5, -0.6, 0.2], [-0.5, -0.6, 0.2]],
                    np.float32)
    draws = [
        dict(mode=g.GL_TRIANGLE_STRIP, vertices=padded.tobytes(), stride=20, first=1, count=4),
        dict(mode=g.GL_TRIANGLE_FAN, vertices=fan.astype(np.float32).tobytes(),
             indices=np.array([9, 0, 1, 2, 3, 4], np.uint16).tobytes(),
             index_type=g.GL_UNSIGNED_SHORT, first=1, count=5),
        dict(mode=g.GL_TRIANGLES, vertices=quad,  # numpy array accepted too
             indices=np.array([0, 1, 2, 0, 2, 3], np.uint8).tobytes(),
             index_type=g.GL_UNSIGNED_BYTE, count=6),
    ]
    got = o.coverage(draws, cam)
    tris = [strip[[0, 1, 2]], strip[[1, 2, 3]],
            fan[[0, 1, 2]], fan[[0, 2, 3]], fan[[0, 3, 4]],
            quad[[0, 1, 2]], quad[[0, 2, 3]]]
    assert_coverage_matches(got, tris, cam, [], "strip+fan+indexed")


def test_nothing_drawn_is_all_black_and_offscreen_is_empty():
    o = oracle()
    cam = CAMERAS["fovy"]
    assert not o.coverage([], cam).any()
    data = TRI.astype(np.float32).tobytes()
    off = [dict(mode=g.GL_TRIANGLES, vertices=data, count=3,
                modelview=[("translate", 40.0, 0.0, 0.0)])]
    assert not o.coverage(off, cam).any()
    behind = [dict(mode=g.GL_TRIANGLES, vertices=data, count=3,
                   modelview=[("translate", 0.0, 0.0, 10.0)])]  # behind the eye
    assert not o.coverage(behind, cam).any()


def test_fbo_target_renders_like_pbuffer():
    cam = CAMERAS["frustum"]
    draws = [dict(mode=g.GL_TRIANGLES, vertices=TRI.astype(np.float32).tobytes(), count=3)]
    a = oracle("pbuffer").coverage(draws, cam)
    b = oracle("fbo").coverage(draws, cam)
    assert oracle("fbo").target == "fbo"
    assert a.any() and np.array_equal(a, b)


def test_bad_draw_is_refused_before_gl_reads_past_the_buffer():
    o = oracle()
    with pytest.raises(ValueError, match="bytes of vertices"):
        o.coverage([dict(mode=g.GL_TRIANGLES, vertices=b"\0" * 24, count=3)],
                   CAMERAS["fovy"])


@pytest.mark.parametrize("cam", sorted(CAMERAS))
def test_projection_is_frustum_times_look_at(cam):
    got = oracle().projection_after(CAMERAS[cam])
    want = g.camera_projection(CAMERAS[cam], W, H)
    assert np.max(np.abs(got - want)) <= 1e-6 * np.max(np.abs(want))


@pytest.mark.parametrize("seed", range(8))
def test_modelview_random_sequence_matches_numpy(seed):
    rng = np.random.default_rng(seed)
    ops = [("load_identity",)] + random_ops(rng, 24)
    got = oracle().modelview_after(ops)
    want = ref_modelview(ops)
    assert got.shape == (4, 4) and got.dtype == np.float64
    err = np.max(np.abs(got - want)) / np.max(np.abs(want))
    assert err <= 1e-6, f"relative error {err:.2e} for {ops}"


def test_modelview_orientation_is_row_major_math():
    got = oracle().modelview_after([("translate", 1.0, 2.0, 3.0)])
    np.testing.assert_array_equal(got[:3, 3], [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(got @ [0, 0, 0, 1], [1, 2, 3, 1])


def test_modelview_stack_errors_are_gl_errors():
    o = oracle()
    with pytest.raises(g.GLError) as ei:
        o.modelview_after([("pop",)])
    assert ei.value.code == g.GL_STACK_UNDERFLOW
    # the oracle is still usable afterwards, from a clean identity
    np.testing.assert_array_equal(o.modelview_after([]), np.identity(4))

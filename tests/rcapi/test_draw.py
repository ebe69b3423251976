"""Drawing (API.md 4, 0.4, 11): modes and winding, index types, what each triangle latches,
the static / dynamic scene and the frame."""
import numpy as np
import pytest

from rcapi import *  # noqa: F401,F403
from rcapi.assembly import triangles
from rcapi.arrays import gather
from rcapi.args import F32_MAX, finite, float32_of
from rcapi.draw import BLAS_ROWS, DENSE_SPAN, _distinct, _over_w, _times_transposed
from rcddk.scene import FLAG_TEXTURE_ONLY, FLAG_TRANSMITTANCE_SHADOW
from .rcapi_state import no_error, snapshot

V = np.array([[i, i * i % 7, (3 * i) % 5] for i in range(8)], np.float32)


def setup(ctx):
    rcEnableClientState(RC_VERTEX_ARRAY)
    rcVertexPointer(3, RC_FLOAT, 0, V)


def test_assembly_rules():
    assert triangles(RC_TRIANGLES, 7).tolist() == [[0, 1, 2], [3, 4, 5]]
    assert triangles(RC_TRIANGLE_STRIP, 6).tolist() == [[0, 1, 2], [2, 1, 3], [2, 3, 4], [4, 3, 5]]
    assert triangles(RC_TRIANGLE_FAN, 5).tolist() == [[0, 1, 2], [0, 2, 3], [0, 3, 4]]
    assert triangles(RC_QUADS, 9).tolist() == [[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]]
    for m in (RC_TRIANGLES, RC_TRIANGLE_STRIP, RC_TRIANGLE_FAN, RC_QUADS):
        assert triangles(m, 2).shape == (0, 3)


@pytest.mark.parametrize("mode", [RC_TRIANGLES, RC_TRIANGLE_STRIP, RC_TRIANGLE_FAN, RC_QUADS])
def test_draw_arrays_modes(ctx, mode):
    setup(ctx)
    rcDrawArrays(mode, 1, 7)
    t = ctx.pending_triangles()
    np.testing.assert_allclose(t.vertices, V[1 + triangles(mode, 7)])
    no_error(ctx)


@pytest.mark.parametrize("type_,dtype", [(RC_UNSIGNED_BYTE, "u1"), (RC_BYTE, "u1"),
                                         (RC_UNSIGNED_SHORT, "<u2"), (RC_SHORT, "<u2"),
                                         (RC_UNSIGNED_INT, "<u4"), (RC_INT, "<u4")])
def test_draw_elements_index_types(ctx, type_, dtype):
    setup(ctx)
    idx = np.array([7, 0, 3, 5, 2, 6], dtype)
    rcDrawElements(RC_TRIANGLE_STRIP, 6, type_, idx)
    np.testing.assert_allclose(ctx.pending_triangles().vertices, V[idx[triangles(RC_TRIANGLE_STRIP, 6)]])
    no_error(ctx)


def test_draw_errors_change_nothing(ctx):
    setup(ctx)
    before = snapshot(ctx)
    for mode in (RC_POINTS, RC_LINES, RC_LINE_STRIP, RC_LINE_LOOP, 0x99):
        rcDrawArrays(mode, 0, 3)
        assert rcGetError() == RC_INVALID_ENUM
    rcDrawArrays(RC_TRIANGLES, 0, -1)
    assert rcGetError() == RC_INVALID_VALUE
    rcDrawElements(RC_TRIANGLES, -1, RC_UNSIGNED_BYTE, bytes(3))
    assert rcGetError() == RC_INVALID_VALUE
    rcDrawElements(RC_TRIANGLES, 3, RC_UNSIGNED_BYTE, None)
    assert rcGetError() == RC_INVALID_OPERATION
    rcDrawElements(RC_TRIANGLES, 3, RC_FLOAT, bytes(12))
    assert rcGetError() == RC_INVALID_ENUM
    rcDrawElements(RC_TRIANGLES, 3, RC_UNSIGNED_SHORT, bytes(5))
    assert rcGetError() == RC_INVALID_VALUE
    rcDrawElements(RC_TRIANGLES, 3, RC_UNSIGNED_INT, np.array([0, 1, 2 ** 31], np.uint32))
    assert rcGetError() == RC_INVALID_VALUE
    assert snapshot(ctx) == before


def test_triangles_latch_material_flags_and_modelview(ctx):
    setup(ctx)
    rcBindMaterial(3)
    rcEnable(RC_USE_TEXTURE_ONLY)
    rcEnable(RC_USE_TRANSMITTANCE_SHADOW)
    rcTranslatef(0, 0, 10)
    rcDrawArrays(RC_TRIANGLES, 0, 3)
    rcBindMaterial(4)
    rcDisable(RC_USE_TEXTURE_ONLY)
    rcLoadIdentity()
    rcDrawArrays(RC_TRIANGLES, 3, 3)
    t = ctx.pending_triangles()
    assert t.material.tolist() == [3, 4]
    assert t.flags.tolist() == [FLAG_TEXTURE_ONLY | FLAG_TRANSMITTANCE_SHADOW, FLAG_TRANSMITTANCE_SHADOW]
    np.testing.assert_allclose(t.vertices[0], V[:3] + [0, 0, 10])
    np.testing.assert_allclose(t.vertices[1], V[3:6])
    assert np.all(t.base_lod == 1.0)


def test_singular_modelview_still_transforms(ctx):
    setup(ctx)
    rcScalef(1, 1, 0)
    rcDrawArrays(RC_TRIANGLES, 0, 3)
    t = ctx.pending_triangles()
    assert np.all(t.vertices[..., 2] == 0)


def test_static_and_dynamic_scene(ctx):
    setup(ctx)
    rcStaticSceneBegin()
    rcDrawArrays(RC_TRIANGLES, 0, 3)
    rcFinish()
    assert rcGetError() == RC_INVALID_OPERATION            # inside Begin/End: ignored
    rcStaticSceneEnd()
    rcDrawArrays(RC_TRIANGLES, 3, 3)
    rcFinish()
    f = ctx.last_frame
    assert len(f.static) == 1 and len(f.dynamic) == 1
    rcFinish()                                             # dynamic triangles last one frame
    assert len(ctx.last_frame.static) == 1 and len(ctx.last_frame.dynamic) == 0
    rcStaticSceneBegin()                                   # without rcSceneAllInit the old
    rcDrawArrays(RC_TRIANGLES, 3, 3)                       # static triangles stay (vendor)
    rcStaticSceneEnd()
    rcFinish()
    assert len(ctx.last_frame.static) == 2
    rcStaticSceneBegin()
    rcStaticSceneEnd()                                     # empty: cancelled, scene kept
    rcFinish()
    assert len(ctx.last_frame.static) == 2
    rcBindMaterial(5)
    rcSceneAllInit()
    assert rcGetIntegerv(RC_MATERIAL_BINDING)[0] == 0
    assert rcIsMaterial(5)
    rcFinish()
    assert len(ctx.last_frame.triangles) == 0
    rcStaticSceneEnd()                                     # not inside Begin: nothing
    no_error(ctx)


EDGE_ROWS = [0, 1, 2, 5, BLAS_ROWS - 1, BLAS_ROWS, BLAS_ROWS + 1, BLAS_ROWS + 2,
             2 * BLAS_ROWS - 1, 2 * BLAS_ROWS, 2 * BLAS_ROWS + 1, 3 * BLAS_ROWS + 5, 24 * BLAS_ROWS + 1]


@pytest.mark.parametrize("rows", EDGE_ROWS + [int(r) for r in np.random.default_rng(16).integers(0, 60000, 12)])
@pytest.mark.parametrize("k", [3, 4])
@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_transforms_in_blocks_equal_one_product(rows, k, dtype):
    """The blocked ``v @ m.T`` gives the one product's values, bit for bit, at every block
    edge (a block of one row would not: BLAS's matrix-vector routine rounds otherwise)."""
    rng = np.random.default_rng(rows + k)
    v, m = (rng.normal(size=(rows, k)) * 100).astype(dtype), rng.normal(size=(k, k))
    got = _times_transposed(v, m)
    assert got.shape == (rows, k) and np.array_equal(got, v @ m.T)


def _id_cases():
    rng = np.random.default_rng(9)
    yield "one", np.array([[7]], np.int64)
    yield "a run", np.arange(30, 30 + 3 * 500, dtype=np.int64).reshape(-1, 3)
    yield "a strip's reuse", np.array([[0, 1, 2], [2, 1, 3], [2, 3, 4]], np.uint32)
    yield "shuffled with repeats", rng.integers(100, 400, (700, 3)).astype(np.uint16)
    yield "gaps, still dense", (rng.integers(0, 90, (40, 3)) * 2 + 5).astype(np.int64)
    yield "sparse", np.array([[0, 10 ** 9, 5], [5, 0, 77]], np.int64)
    n = 64
    yield "span at the table's limit", np.array([[0, DENSE_SPAN * 3 * n - 1, 1]] * n, np.int64)
    yield "span past it", np.array([[0, DENSE_SPAN * 3 * n, 1]] * n, np.int64)


@pytest.mark.parametrize("name,used", list(_id_cases()), ids=[c[0] for c in _id_cases()])
def test_distinct_ids_are_numpys_unique(name, used):
    """The table over a dense range and the sort give what np.unique gives: the same ids
    (values and dtype) and the same inverse, shaped like the draw's triangles."""
    ids, inv = _distinct(used)
    want_ids, want_inv = np.unique(used, return_inverse=True)
    assert ids.dtype == want_ids.dtype and np.array_equal(ids, want_ids)
    assert inv.shape == used.shape and np.array_equal(inv, want_inv.reshape(used.shape))
    assert np.array_equal(ids[inv], used)


def test_perspective_divides_take_the_general_path_unless_every_w_is_1():
    """_over_w for positions and texture coordinates: the fast path for w (q) all 1 returns
    the same values as the division, and a single other w (0, 2, -0.5, NaN) sends the whole
    array through it."""
    rng = np.random.default_rng(3)
    h = rng.normal(size=(50, 4)) * 10
    h[:, 3] = 1.0
    assert np.array_equal(_over_w(h, 3), h[:, :3]) and np.array_equal(_over_w(h, 2), h[:, :2])
    for w in (0.0, 2.0, -0.5):
        g = h.copy()
        g[7, 3] = w
        want = g[:, :3].copy()
        if w != 0:
            want[7] = g[7, :3] / w
        assert np.array_equal(_over_w(g, 3), want)
        want_st = g[:, :2].copy()
        if w != 0:
            want_st[7] = g[7, :2] / w
        assert np.array_equal(_over_w(g, 2), want_st)
    g = h.copy()
    g[3, 3] = np.nan
    assert np.isnan(_over_w(g, 3)[3]).all() and np.isnan(_over_w(g, 2)[3]).all()
    assert np.array_equal(_over_w(g, 3)[4:], h[4:, :3])


@pytest.mark.parametrize("indices", [np.arange(4, 9), np.array([4, 5, 7, 8]), np.array([8, 7, 6, 5]),
                                     np.array([2]), np.array([3, 3, 4]), range(4, 9), range(2, 3),
                                     range(1, 9, 3)], ids=repr)
def test_gather_reads_each_vertex_at_its_stride(indices):
    """Rows of a strided interleaved buffer, as a run (a view) or any other index list,
    against each vertex's bytes decoded one by one."""
    stride, offset = 20, 8
    raw = np.random.default_rng(1).integers(0, 256, offset + 10 * stride, dtype=np.uint8)
    got = gather(raw, offset, stride, 3, np.dtype("<f4"), indices)
    want = np.array([raw[offset + i * stride: offset + i * stride + 12].view("<f4") for i in indices])
    assert np.array_equal(got, want, equal_nan=True)


@pytest.mark.parametrize("value", [1.5, -2.0, F32_MAX, -F32_MAX, F32_MAX * (1 + 2.0 ** -30),
                                   -F32_MAX * (1 + 2.0 ** -30), F32_MAX * 1.01, np.inf, -np.inf,
                                   np.nan, 1e300], ids=repr)
def test_float32_of_fails_where_finite_fails(value):
    """float32_of tests the rounded values: the values just past float32's maximum (which
    round down to it) fail as finite() fails them; passing values are astype(float32)'s, from
    a strided view too."""
    h = np.random.default_rng(2).normal(size=(40, 4)) * 1e3
    h[17, 1] = value
    for a in (h, h[:, :3], h[:, 1]):
        got = float32_of(a)
        assert (got is None) == (not finite(a))
        if got is not None:
            assert got.flags.c_contiguous and np.array_equal(got, a.astype(np.float32))

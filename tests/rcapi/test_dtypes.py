"""The dtype rule of client memory (issue 18, docs/api.md): a numpy array of numbers whose
dtype is not the declared type is converted to it; a value the type cannot hold is
RC_INVALID_VALUE, never wrapped; uint8 arrays, structured arrays, bytes and buffers are
memory, read as the type says. Every numpy number dtype against every declared type."""
import numpy as np
import pytest

from rcapi import *  # noqa: F401,F403
from .rcapi_state import no_error, snapshot

SOURCES = ["bool", "i1", "u1", "i2", "u2", "i4", "u4", "i8", "u8", "f2", "f4", "f8"]
C_TYPES = {RC_BYTE: "i1", RC_UNSIGNED_BYTE: "u1", RC_SHORT: "<i2", RC_UNSIGNED_SHORT: "<u2",
           RC_INT: "<i4", RC_UNSIGNED_INT: "<u4", RC_FIXED: "<i4", RC_FLOAT: "<f4"}
VERTEX_TYPES = [RC_BYTE, RC_SHORT, RC_FIXED, RC_FLOAT]
INDEX_TYPES = [RC_UNSIGNED_BYTE, RC_BYTE, RC_UNSIGNED_SHORT, RC_SHORT, RC_UNSIGNED_INT, RC_INT]
TRI = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)


def _holds(dtype: np.dtype, v) -> bool:
    """Whether ``dtype`` holds the number ``v`` exactly (the independent expectation)."""
    if dtype.kind == "b":
        return v in (0, 1)
    if dtype.kind == "f":
        with np.errstate(over="ignore"):
            return float(np.array(v, dtype)) == v
    info = np.iinfo(dtype)
    return float(v).is_integer() and info.min <= v <= info.max


def _sample(src: np.dtype) -> np.ndarray:
    """3 x 3 small values the source dtype holds (negative ones where it can)."""
    if src.kind == "b":
        return np.array([[0, 1, 0], [1, 1, 0], [0, 0, 1]])
    v = np.array([[-1, 2, -3], [4, -5, 6], [-7, 8, 9]])
    return np.abs(v) if src.kind == "u" else v


def _out_of_range(src: np.dtype, type_: int):
    """A value ``src`` holds and the declared type does not, or None."""
    dst = np.dtype(C_TYPES[type_])
    if dst.kind == "f":
        return 1e39 if _holds(src, 1e39) else None
    info = np.iinfo(dst)
    for v in (info.max + 1, info.min - 1, 0.5):
        if _holds(src, v) and not _holds(dst, v):
            return v
    return None


def _vertices(ctx, type_, pointer):
    rcEnableClientState(RC_VERTEX_ARRAY)
    rcVertexPointer(3, type_, 0, pointer)
    ctx.frame.dynamic = []
    rcDrawArrays(RC_TRIANGLES, 0, 3)
    return ctx.pending_triangles().vertices.astype(float)   # world space is kept as float32


@pytest.mark.parametrize("type_", VERTEX_TYPES, ids=lambda t: f"{t:#x}")
@pytest.mark.parametrize("src", SOURCES)
def test_vertex_arrays(ctx, src, type_):
    src = np.dtype(src)
    values = _sample(src)
    arr = values.astype(src)
    if src == np.uint8:                      # memory: the bytes, read as the type says
        raw = np.zeros(9 * np.dtype(C_TYPES[type_]).itemsize, np.uint8)
        raw[:arr.size] = arr.ravel()
        expect = np.frombuffer(raw.tobytes(), C_TYPES[type_]).reshape(3, 3).astype(float)
        if type_ == RC_FIXED:
            expect /= 65536
        np.testing.assert_array_equal(_vertices(ctx, type_, raw)[0], expect.astype(np.float32))
        no_error(ctx)
        return
    if type_ == RC_FIXED and src.kind == "f":
        with pytest.raises(TypeError, match="RC_FIXED"):
            rcVertexPointer(3, type_, 0, arr)
        return
    if type_ == RC_FIXED:                    # S15.16 words: value * 65536 where src holds it
        words = values * 65536
        arr = words.astype(src) if all(_holds(src, w) for w in words.ravel()) else arr
        expect = arr.astype(float) / 65536
    else:
        expect = arr.astype(float)
    np.testing.assert_array_equal(_vertices(ctx, type_, arr)[0], expect.astype(np.float32))
    no_error(ctx)
    bad = _out_of_range(src, type_)
    if bad is not None:
        arr = arr.copy()
        arr[1, 1] = bad
        rcVertexPointer(3, type_, 0, arr)
        before = snapshot(ctx)
        rcDrawArrays(RC_TRIANGLES, 0, 3)
        assert rcGetError() == RC_INVALID_VALUE, (src, type_, bad)
        assert snapshot(ctx) == before


@pytest.mark.parametrize("type_", INDEX_TYPES, ids=lambda t: f"{t:#x}")
@pytest.mark.parametrize("src", SOURCES)
def test_index_arrays(ctx, src, type_):
    src = np.dtype(src)
    rcEnableClientState(RC_VERTEX_ARRAY)
    rcVertexPointer(3, RC_FLOAT, 0, TRI)
    order = [1, 0, 1] if src.kind == "b" else [2, 0, 1]
    if src == np.uint8:                      # memory: the little-endian bytes of the indices
        indices = np.array(order, C_TYPES[type_]).view(np.uint8)
    else:
        indices = np.array(order, src)
    rcDrawElements(RC_TRIANGLES, 3, type_, indices)
    no_error(ctx)
    np.testing.assert_array_equal(ctx.pending_triangles().vertices[0], TRI[order])
    bad = _out_of_range(src, type_) if src != np.uint8 else None
    if src.kind in "iuf" and src != np.uint8 and np.dtype(C_TYPES[type_]).kind == "u" \
            and _holds(src, -1):
        bad = -1 if bad is None else bad
    if bad is not None:
        indices = np.array([0, 1, 2], src)
        indices[1] = bad
        before = snapshot(ctx)
        rcDrawElements(RC_TRIANGLES, 3, type_, indices)
        assert rcGetError() == RC_INVALID_VALUE, (src, type_, bad)
        assert snapshot(ctx) == before


def test_only_the_values_a_draw_reads_are_converted(ctx):
    rcEnableClientState(RC_VERTEX_ARRAY)
    rcVertexPointer(3, RC_FLOAT, 0, TRI)
    indices = np.array([2, 0, 1, 70000], np.int64)   # the fourth index is never read
    rcDrawElements(RC_TRIANGLES, 3, RC_UNSIGNED_SHORT, indices)
    no_error(ctx)
    rcDrawElements(RC_TRIANGLES, 4, RC_UNSIGNED_SHORT, indices)
    assert "70000" in ctx.errors.why and "RC_UNSIGNED_SHORT" in ctx.errors.why
    assert rcGetError() == RC_INVALID_VALUE


def test_converted_arrays_are_read_at_draw_time(ctx):
    v = TRI.astype(np.float64)
    rcEnableClientState(RC_VERTEX_ARRAY)
    rcVertexPointer(3, RC_FLOAT, 0, v)
    v[0] = (5, 5, 5)
    rcDrawArrays(RC_TRIANGLES, 0, 3)
    np.testing.assert_array_equal(ctx.pending_triangles().vertices[0, 0], (5, 5, 5))


def test_stride_counts_bytes_of_the_declared_type(ctx):
    interleaved = np.array([[0, 0, 0, 9, 9], [1, 0, 0, 9, 9], [0, 1, 0, 9, 9]], np.float64)
    rcEnableClientState(RC_VERTEX_ARRAY)
    rcVertexPointer(3, RC_FLOAT, 20, interleaved)    # 5 float32 values per vertex
    rcDrawArrays(RC_TRIANGLES, 0, 3)
    no_error(ctx)
    np.testing.assert_array_equal(ctx.pending_triangles().vertices[0], TRI)


def test_structured_arrays_and_buffers_keep_byte_semantics(ctx):
    rec = np.zeros(3, dtype=[("pos", "<f4", 3), ("pad", "<i4")])
    rec["pos"] = TRI
    rcEnableClientState(RC_VERTEX_ARRAY)
    rcVertexPointer(3, RC_FLOAT, 16, rec)
    rcDrawArrays(RC_TRIANGLES, 0, 3)
    no_error(ctx)
    np.testing.assert_array_equal(ctx.pending_triangles().vertices[0], TRI)
    with pytest.raises(TypeError, match="complex"):
        rcVertexPointer(3, RC_FLOAT, 0, TRI.astype(np.complex64))


def test_texture_pixels_follow_the_rule(ctx):
    texels = (np.arange(16 * 16 * 3) % 256).reshape(16, 16, 3)
    rcBindTexture(RC_TEXTURE_2D, 1)
    rcTexImage2D(RC_TEXTURE_2D, 0, RC_RGB, 16, 16, 0, RC_RGB, RC_UNSIGNED_BYTE, texels)  # int64
    no_error(ctx)
    np.testing.assert_array_equal(ctx.textures.current.levels[0][..., :3], texels)
    texels[0, 0, 0] = 256
    rcTexImage2D(RC_TEXTURE_2D, 0, RC_RGB, 16, 16, 0, RC_RGB, RC_UNSIGNED_BYTE, texels)
    assert rcGetError() == RC_INVALID_VALUE

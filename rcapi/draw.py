"""Drawing (API.md 4): rcDrawArrays / rcDrawElements turn client arrays into world-space
triangles, consumed at draw time.

Per draw: the vertex indices of the mode's triangles are read from the enabled arrays
(bounds-checked), positions go through the current modelview (or, with the OES matrix
palette, through the weighted palette matrices, as in GL), normals through the inverse
transpose, texture coordinates through the texture matrix. Each triangle latches the
current material, the RC_USE_* primitive flags and its texture LOD base. No normal array:
flat normals from the positions (v1 - v0) x (v2 - v0). The vendor's ways are switches of
the profile (rcapi.compat): palette, singular_modelview, texture_matrix, flat_normal_y,
element_offset_zero.
"""
from __future__ import annotations

import numpy as np

from rcddk.scene import TriangleSet, face_normals

from . import args, arrays, assembly, typed
from .constants import (RC_BYTE, RC_COLOR_ARRAY, RC_ELEMENT_ARRAY_BUFFER, RC_INT,
                        RC_MATRIX_INDEX_ARRAY_OES, RC_NORMAL_ARRAY, RC_SHORT,
                        RC_TEXTURE_COORD_ARRAY, RC_TRIANGLES, RC_UNSIGNED_BYTE, RC_UNSIGNED_INT,
                        RC_UNSIGNED_SHORT, RC_VERTEX_ARRAY, RC_WEIGHT_ARRAY_OES)
from .accepted import Enums
from .entry import api
from .errors import invalid_operation, invalid_value
from .materials import DIFFUSE_SLOT, NORMAL_SLOT
from .matrices import PALETTE_SIZE, normal_matrix

INDEX_DTYPES: dict[int, np.dtype] = {RC_UNSIGNED_BYTE: np.dtype("u1"), RC_BYTE: np.dtype("u1"),
                                     RC_UNSIGNED_SHORT: np.dtype("<u2"), RC_SHORT: np.dtype("<u2"),
                                     RC_UNSIGNED_INT: np.dtype("<u4"), RC_INT: np.dtype("<u4")}
INDEX_TYPES = Enums.of_values("index type", INDEX_DTYPES,
                              doc="the signed names are read unsigned, as the vendor does")
SHADED_ARRAYS = (RC_VERTEX_ARRAY, RC_NORMAL_ARRAY, RC_TEXTURE_COORD_ARRAY, RC_COLOR_ARRAY)
SKIN_ARRAYS = (RC_MATRIX_INDEX_ARRAY_OES, RC_WEIGHT_ARRAY_OES)


def _homogeneous(v: np.ndarray) -> np.ndarray:
    """(U, 4) float64 rows (x, y, z, w) of the values ``v`` (U, k), z = 0 and w = 1 where k
    leaves them out. Filled a column at a time: a (U, 3) float32 view of client memory
    converted in one assignment ran a cast loop per row of three values, three times longer."""
    out = np.empty((len(v), 4))
    for j in range(4):
        out[:, j] = v[:, j] if j < v.shape[1] else (1.0 if j == 3 else 0.0)
    return out


BLAS_ROWS = 8192
"""Rows per matrix product in ``_times_transposed``, at least and fewer than twice: OpenBLAS
runs a product of M x N x K on one thread when M*N*K <= 4 * 65536, which 16383 rows of a 4x4
(or 3x3) product are. Woken, its threads contend with numba's for the machine's cores (a
196k-vertex draw: 50-80 ms instead of 2 ms, and the kd-tree build after it slower).
No block is smaller than BLAS_ROWS rows unless it is the whole array: a product of one row
goes to another BLAS routine, whose sums round otherwise (tests/rcapi/test_draw.py)."""


def _times_transposed(v: np.ndarray, m: np.ndarray) -> np.ndarray:
    """``v @ m.T`` for rows ``v`` (U, K) and a K x K matrix ``m``, in blocks of BLAS_ROWS to
    2 * BLAS_ROWS - 1 rows (the last takes the remainder), bit for bit the one product."""
    out = np.empty((len(v), m.shape[0]), dtype=np.result_type(v, m))
    mt = m.T
    edges = [*range(0, max(len(v) // BLAS_ROWS, 1) * BLAS_ROWS, BLAS_ROWS), len(v)]
    for s, e in zip(edges[:-1], edges[1:]):
        np.matmul(v[s:e], mt, out=out[s:e])
    return out


def _over_w(h: np.ndarray, n: int) -> np.ndarray:
    """The first ``n`` columns of homogeneous rows ``h`` (U, 4) over their w where w is not 0,
    else as they are: positions (n = 3) and texture coordinates over q (n = 2). x / 1 is x,
    so rows whose w is 1 (every row of the usual draw: then no division at all) keep their
    values, as a view of ``h``."""
    w = h[:, 3:4]
    if (w == 1).all():
        return h[:, :n]
    return np.where(w != 0, h[:, :n] / np.where(w == 0, 1, w), h[:, :n])


DENSE_SPAN = 4
"""``_distinct`` tables ids whose range is at most this many times the number of entries."""


def _distinct(used: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(used, return_inverse=True)`` with the inverse shaped like ``used``: the
    sorted distinct vertex ids and each entry's index among them. A draw's ids are nearly
    always a dense range, which a table over the range marks and ranks in two linear passes
    instead of a sort (196k ids: 8 -> 1.5 ms); sparse ids take numpy's sort."""
    lo, hi = int(used.min()), int(used.max())
    span = hi - lo + 1
    if span > DENSE_SPAN * used.size:
        ids, inv = np.unique(used, return_inverse=True)
        return ids, inv.reshape(used.shape)
    off = used - lo
    present = np.zeros(span, dtype=bool)
    present[off] = True
    rank = np.cumsum(present, dtype=np.intp) - 1
    return (np.flatnonzero(present) + lo).astype(used.dtype), rank[off]


def _skinned(ctx) -> bool:
    """The draw's positions go through the matrix palette (its two arrays are set)."""
    ia, wa = ctx.arrays[RC_MATRIX_INDEX_ARRAY_OES], ctx.arrays[RC_WEIGHT_ARRAY_OES]
    return ctx.matrices.palette_enabled and not (ia.is_null or wa.is_null or ia.size == 0
                                                  or wa.size == 0)


def _skin(ctx, ids: np.ndarray | range):
    """Per-vertex blended palette matrices (U, 4, 4) and normal matrices, or None."""
    if not _skinned(ctx):
        return None
    ms = ctx.matrices
    idx = arrays.read(ctx, RC_MATRIX_INDEX_ARRAY_OES, ids)
    w = arrays.read(ctx, RC_WEIGHT_ARRAY_OES, ids)
    k = min(idx.shape[1], w.shape[1])
    idx, w = idx[:, :k], w[:, :k]
    valid = idx < PALETTE_SIZE
    w = np.where(valid, w, 0.0)
    idx = np.where(valid, idx, 0)
    pal = np.stack(ms.palette)
    blended = np.einsum("uk,ukij->uij", w, pal[idx])
    if ctx.compat.has("palette"):  # the vendor: the blend after the modelview, its normal matrix
        mv = ms.modelview
        if _invertible(mv):
            return blended @ mv, np.stack([normal_matrix(p) @ normal_matrix(mv) for p in blended])
        return blended, np.stack([normal_matrix(p) for p in blended])
    nrm = np.stack([normal_matrix(p) for p in ms.palette])
    return blended, np.einsum("uk,ukij->uij", w, nrm[idx])


def _invertible(m: np.ndarray) -> bool:
    """The modelview has an inverse (the vendor's test before it transforms anything)."""
    det = np.linalg.det(m)
    return bool(det != 0 and np.isfinite(det))


def _tangent_frame(v: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """(T, 3, 3) tangent, bitangent, normal per triangle (ALGORITHMS.md 6.8)."""
    p1, p2 = v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]
    d1, d2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    den = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    r = np.divide(1.0, den, out=np.zeros_like(den), where=den != 0)[:, None]
    t = r * (d2[:, 1:2] * p1 - d1[:, 1:2] * p2)
    b = r * (d1[:, 0:1] * p2 - d2[:, 0:1] * p1)
    tb = np.cross(t, b)
    ln = np.sqrt(np.linalg.norm(tb, axis=1, keepdims=True))
    n = np.divide(tb, ln, out=np.zeros_like(tb), where=ln > 0)
    flip = np.einsum("ij,ij->i", n, np.cross(p2, p1)) < 0
    n[flip] *= -1
    t[flip] *= -1
    return np.stack([t, b, n], axis=1)


def _base_lod(v: np.ndarray, uv: np.ndarray, tex_size, pixel_size) -> np.ndarray:
    """Texture LOD base per triangle (ALGORITHMS.md 6.7); 1.0 for zero areas."""
    u, w = uv[..., 0], uv[..., 1]
    a_uv = np.abs((u[:, 0] * w[:, 1] + u[:, 1] * w[:, 2] + u[:, 2] * w[:, 0])
                  - (u[:, 1] * w[:, 0] + u[:, 2] * w[:, 1] + u[:, 0] * w[:, 2]))
    a_xyz = np.linalg.norm(np.cross(v[:, 2] - v[:, 0], v[:, 1] - v[:, 0]), axis=1)
    num = pixel_size[0] * pixel_size[1] * a_uv * tex_size[0] * tex_size[1]
    ok = (a_uv > 0) & (a_xyz > 0)
    return np.where(ok, np.sqrt(np.divide(num, a_xyz, out=np.ones_like(num), where=ok)), 1.0)


def arrays_read(ctx) -> tuple[int, ...]:
    """The arrays a draw reads; () when it draws nothing (no vertex array, or a NULL one)."""
    arr = ctx.arrays
    if not arr[RC_VERTEX_ARRAY].enabled:
        return ()
    if any(arr[k].enabled and arr[k].is_null for k in SHADED_ARRAYS):
        return ()
    read = tuple(k for k in SHADED_ARRAYS if arr[k].enabled)
    return read + SKIN_ARRAYS if _skinned(ctx) else read


def _not_finite(what: str):
    return invalid_value(f"the draw's {what} are not finite after the transform (NaN, an infinity "
                         f"or beyond float32's range of {args.F32_MAX:g}): nothing is drawn")


def _corner_ids(mode: int, vertex_ids: np.ndarray | range) -> tuple[np.ndarray | range, np.ndarray | None]:
    """The draw's distinct vertex ids, ascending, and each triangle corner's index among them
    (T, 3). A range of RC_TRIANGLES (an rcDrawArrays) is its own: its first T * 3 ids, in
    order, and None for the corners (the ids' order), with no table and no gather."""
    if isinstance(vertex_ids, range) and mode == RC_TRIANGLES:
        return vertex_ids[:len(vertex_ids) // 3 * 3], None
    ids = np.asarray(vertex_ids, dtype=np.int64) if isinstance(vertex_ids, range) else vertex_ids
    tri = assembly.triangles(mode, len(ids))
    return _distinct(ids[tri]) if len(tri) else (ids[:0], tri)


@np.errstate(invalid="ignore", over="ignore")  # non-finite results are checked, not warned of
def triangles_for(ctx, mode: int, vertex_ids: np.ndarray | range) -> TriangleSet | None:
    """The world-space triangles of one draw; None when it draws nothing. No state changes.

    ``vertex_ids``: the draw's vertex sequence, a range for rcDrawArrays.

    Positions, normals and texture coordinates that are not finite after their transforms
    are RC_INVALID_VALUE (one reduction each over the draw's distinct vertices), so no
    non-finite value ever reaches the driver. The transforms run in float64 on the distinct
    vertices; their results are rounded to float32 (what the driver keeps) before they are
    spread to the triangles' corners, and the float64 values are spread only for what is
    computed from them per triangle (flat normals, tangent frames, LOD bases).
    """
    if not arrays_read(ctx):
        return None
    arr = ctx.arrays
    ids, inv = _corner_ids(mode, vertex_ids)
    if len(ids) == 0:
        return None

    def corners(a: np.ndarray) -> np.ndarray:
        """Per-vertex rows (U, k) as (T, 3, k) rows of the triangles' corners."""
        return a.reshape(-1, 3, a.shape[1]) if inv is None else a[inv]

    pos = _homogeneous(arrays.read(ctx, RC_VERTEX_ARRAY, ids, keep_float32=True))
    nrm = arrays.read(ctx, RC_NORMAL_ARRAY, ids) if arr[RC_NORMAL_ARRAY].enabled else None
    tc = _homogeneous(arrays.read(ctx, RC_TEXTURE_COORD_ARRAY, ids, keep_float32=True)) \
        if arr[RC_TEXTURE_COORD_ARRAY].enabled else None
    if arr[RC_COLOR_ARRAY].enabled:
        arrays.read(ctx, RC_COLOR_ARRAY, ids)  # checked like the others, unused for shading
    skin = _skin(ctx, ids)
    if skin is None:
        mv = ctx.matrices.modelview
        if ctx.compat.has("singular_modelview") and not _invertible(mv):
            mv = np.eye(4)  # the vendor uses positions and normals untransformed
        world = _over_w(_times_transposed(pos, mv), 3)
        if nrm is not None:
            nrm = _times_transposed(nrm, normal_matrix(mv))
    else:
        world = _over_w(np.einsum("uij,uj->ui", skin[0], pos), 3)
        if nrm is not None:
            nrm = np.einsum("uij,uj->ui", skin[1], nrm)
    world32 = args.float32_of(world)
    if world32 is None:
        raise _not_finite("positions")
    nrm32 = None if nrm is None else args.float32_of(nrm)
    if nrm is not None and nrm32 is None:
        raise _not_finite("normals")
    tm = ctx.matrices.texture
    if tc is None:
        tc = np.tile([0.0, 0.0, 0.0, 1.0], (len(ids), 1))
    if ctx.compat.has("texture_matrix"):  # the vendor: the 2x2 part, t from the updated s
        s_ = tc[:, 0] * tm[0, 0] + tc[:, 1] * tm[0, 1]
        uv = np.stack([s_, s_ * tm[1, 0] + tc[:, 1] * tm[1, 1]], axis=1)
    else:
        uv = _over_w(_times_transposed(tc, tm), 2)
    uv32 = args.float32_of(uv)
    if uv32 is None:
        raise _not_finite("texture coordinates")
    v, uvt = corners(world32), corners(uv32)
    m = ctx.materials.cur
    normals = None if nrm32 is None else corners(nrm32)
    dtex = m.slots[DIFFUSE_SLOT].texture
    textured = dtex is not None and dtex.has_image
    flat_y = normals is None and ctx.compat.has("flat_normal_y")
    # the float64 corners where something is computed from them per triangle (else the
    # float32 ones stand in, unread)
    per_triangle = flat_y or m.slots[NORMAL_SLOT].enabled or textured
    v64 = corners(world) if per_triangle else v
    uv64 = corners(uv) if per_triangle else uvt
    if flat_y:  # the vendor's sign slip
        flat = face_normals(v64) * np.array([1.0, -1.0, 1.0], np.float32)
        normals = np.repeat(flat[:, None, :], 3, axis=1)
    if m.slots[NORMAL_SLOT].enabled:
        normals = _tangent_frame(v64, uv64)
        if not args.finite(normals):
            raise _not_finite("tangent frames")
    lod = _base_lod(v64, uv64, dtex.size, ctx.camera.pixel_size) if textured else None
    if lod is not None and not args.finite(lod):
        raise _not_finite("texture LOD bases")
    n = len(v)
    return TriangleSet(v, material=np.full(n, ctx.materials.current), normals=normals, uvs=uvt,
                       flags=np.full(n, ctx.options.primitive_flags), base_lod=lod)


def _mode(mode) -> int:
    return assembly.MODES.check(args.enum(mode, "mode"))


@api(accepts={"mode": assembly.MODES})
def rcDrawArrays(ctx, mode, first, count) -> None:
    mode = _mode(mode)
    first, count = args.integer(first, "first"), args.integer(count, "count")
    if count < 0:
        raise invalid_value(f"count {count}")
    if first < 0:
        raise invalid_value(f"first {first}: the arrays are never read before their start")
    used = assembly.used_vertices(mode, count)
    read = arrays_read(ctx)
    if not (used and read):
        return
    for which in read:  # the counts against the arrays before anything is allocated
        arrays.check_extent(ctx, which, first, first + used - 1)
    tris = triangles_for(ctx, mode, range(first, first + used))
    if tris is not None:
        ctx.frame.add(tris)


@api(accepts={"mode": assembly.MODES, "type": INDEX_TYPES})
def rcDrawElements(ctx, mode, count, type, indices) -> None:
    mode = _mode(mode)
    count = args.integer(count, "count")
    if count < 0:
        raise invalid_value(f"count {count}")
    ebo = ctx.buffers.bound[RC_ELEMENT_ARRAY_BUFFER]
    if ebo:
        store = ctx.buffers.objects[ebo].store
        if store is None:
            raise invalid_operation("the bound RC_ELEMENT_ARRAY_BUFFER has no store")
        offset = 0 if indices is None else indices
        if not isinstance(offset, (int, np.integer)) or isinstance(offset, bool):
            raise TypeError("indices: with an RC_ELEMENT_ARRAY_BUFFER bound, indices is a byte "
                            f"offset (int), not {offset.__class__.__name__}")
        if offset == 0 and ctx.compat.has("element_offset_zero"):
            raise invalid_operation("indices is NULL: offset 0 into the element buffer (the vendor "
                                    "reads it as NULL: switch element_offset_zero)")
        raw, offset = np.frombuffer(store, dtype=np.uint8), int(offset)
    else:
        if indices is None:
            raise invalid_operation("indices is NULL")
        if isinstance(indices, (int, np.integer)):
            raise TypeError("indices: an int is an offset and needs a bound RC_ELEMENT_ARRAY_BUFFER")
    type_ = INDEX_TYPES.check(args.enum(type, "type"))
    dt = INDEX_DTYPES[type_]
    if not ebo:
        typed.check_pointer(indices, type_, "indices")
        raw = typed.declared_bytes(indices, type_, "indices", count)
        offset = 0
    if offset < 0 or offset + count * dt.itemsize > raw.size:
        raise invalid_value(f"indices hold {max(raw.size - offset, 0)} bytes; {count} indices of "
                            f"{dt.itemsize} bytes needed")
    ids = raw[offset:offset + count * dt.itemsize].copy().view(dt).astype(np.int64)
    tris = triangles_for(ctx, mode, ids)
    if tris is not None:
        ctx.frame.add(tris)

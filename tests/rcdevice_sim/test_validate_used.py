"""The decoder's checks of the referenced primitives (rcdevice_sim.scene._validate_used):
the whole-array fast path gives the same first error, and the same material names, as the
check of the used rows one by one."""
import numpy as np
import pytest

from rcdevice_sim.scene import MalformedImage, _validate_used
from rchal.spec.numformats import F24_MAX_MAG
from rchal.spec.records import MATERIAL_COUNT, PRIM_TYPE_GROUP, PRIM_TYPE_TRIANGLE
from rchal.spec.registers import ERR_PRIMITIVE, ERR_SATURATED


def _reference(used, tris, info):
    """The checks over the used rows, in their order (the decoder's rule)."""
    coef_raw, axis, mat, ptype = tris[4], tris[1], tris[2], tris[5]
    for bad, code in ((ptype[used] != PRIM_TYPE_TRIANGLE, "type"), (axis[used] > 2, "axis"),
                      (mat[used] >= MATERIAL_COUNT, "mat"),
                      (((coef_raw[used] & F24_MAX_MAG) == F24_MAX_MAG).any(axis=1), "sat"),
                      (((info[3][used] & F24_MAX_MAG) == F24_MAX_MAG).any(axis=1), "sat")):
        if bad.any():
            return code, int(used[np.flatnonzero(bad)[0]])
    return np.unique(mat[used]).astype(np.int64)


def _case(rng, n):
    coef = rng.integers(0, 0x7FFFFE, (n, 9), dtype=np.uint32)
    inf = rng.integers(0, 0x7FFFFE, (n, 16), dtype=np.uint32)
    axis = rng.integers(0, 3, n).astype(np.int32)
    mat = rng.integers(0, 40, n).astype(np.int32)
    ptype = np.full(n, PRIM_TYPE_TRIANGLE, np.uint32)
    return [coef, axis, mat, np.zeros(n, np.int32), coef, ptype], [None, None, None, inf]


@pytest.mark.parametrize("seed", range(40))
def test_validate_used_matches_the_check_of_the_used_rows(seed):
    rng = np.random.default_rng(seed)
    n = 200
    tris, info = _case(rng, n)
    used = np.arange(n) if seed % 2 else np.flatnonzero(rng.random(n) < 0.6)
    for _ in range(seed % 4):   # flaws, in used or unused rows
        p = int(rng.integers(0, n))
        what = rng.integers(0, 5)
        if what == 0:
            tris[5][p] = PRIM_TYPE_GROUP
        elif what == 1:
            tris[1][p] = 3
        elif what == 2:
            tris[2][p] = MATERIAL_COUNT + 3
        elif what == 3:
            tris[4][p, rng.integers(0, 9)] |= F24_MAX_MAG
        else:
            info[3][p, rng.integers(0, 16)] = 0x800000 | F24_MAX_MAG
    want = _reference(used, tris, info)
    if isinstance(want, tuple):
        with pytest.raises(MalformedImage) as e:
            _validate_used(used, tris, info)
        assert e.value.address == want[1]
        assert e.value.code == (ERR_SATURATED if want[0] == "sat" else ERR_PRIMITIVE)
    else:
        got = _validate_used(used, tris, info)
        assert got.dtype == want.dtype and np.array_equal(got, want)

"""The exact subtrees' job-local data (rcddk.kdtree.exact.gather_bounds, bounds.bound_data)
against the numpy twin bounds.prepare, on random and degenerate bounds."""
from __future__ import annotations

import numpy as np
import pytest

from rcddk.kdtree import bounds
from rcddk.kdtree.cost import MAX_TDN
from rcddk.kdtree.exact import gather_bounds

F32 = np.float32


def _bounds(kind: str, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Quantised (n, 3) lo <= hi of a kind of scene."""
    if kind == "random":
        lo = rng.normal(size=(n, 3)) * 10
        hi = lo + rng.random((n, 3))
    elif kind == "planar_and_duplicates":
        lo = rng.integers(-4, 5, (n, 3)).astype(float)
        hi = lo + rng.integers(0, 2, (n, 3))
        lo[n // 2:] = lo[:n - n // 2]
        hi[n // 2:] = hi[:n - n // 2]
    else:                            # f24 range edges: zero, flushed, saturated magnitudes
        mag = rng.choice([0.0, 1e-30, 2.0 ** -62, 2.0 ** -61, 1.0, 2.0 ** 64, 2.0 ** 65, 1e30], (n, 3))
        lo = mag * rng.choice([-1.0, 1.0], (n, 3))
        hi = np.maximum(lo, mag)
    lo_q = bounds.quantise_bits(lo.astype(F32))
    hi_q = bounds.quantise_bits(hi.astype(F32))
    return lo_q, np.maximum(lo_q, hi_q)


@pytest.mark.parametrize("kind", ["random", "planar_and_duplicates", "f24_edges"])
def test_gathered_bounds_match_prepare(kind):
    rng = np.random.default_rng(len(kind))
    n = 2000
    lo_q, hi_q = _bounds(kind, n, rng)
    ids = np.sort(rng.choice(n, MAX_TDN, replace=False)).astype(np.int32)
    local = [np.zeros((3, MAX_TDN), t) for t in (F32, F32, np.uint8, np.uint8, np.bool_, np.bool_,
                                                 np.uint32, np.uint32)]
    gather_bounds(np.ascontiguousarray(lo_q.T), np.ascontiguousarray(hi_q.T), ids, len(ids), *local)
    ref = bounds.prepare(lo_q, hi_q)
    names = ("lo", "hi", "flo", "fhi", "okl", "okh", "klo", "khi")
    for name, got in zip(names, local):
        np.testing.assert_array_equal(got, getattr(ref, name)[:, ids], err_msg=name)

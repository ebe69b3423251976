"""The exact subtrees' job-local data (rcddk.kdtree.exact.gather_bounds, bounds.bound_data)
against the numpy twin bounds.prepare, and the subtree roots built from it against the
one-node chooser, on random and degenerate inputs."""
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
    m = len(ids)
    local = [np.zeros((3, 2 * MAX_TDN), t) for t in (F32, np.uint8, np.bool_, np.uint32)]
    gather_bounds(np.ascontiguousarray(lo_q.T), np.ascontiguousarray(hi_q.T), ids, m, *local)
    ref = bounds.prepare(lo_q, hi_q)
    for name, got in zip(("pos", "flag", "ok", "key"), local):
        lo_name, hi_name = {"pos": ("lo", "hi"), "flag": ("flo", "fhi"), "ok": ("okl", "okh"),
                            "key": ("klo", "khi")}[name]
        np.testing.assert_array_equal(got[:, 0:2 * m:2], getattr(ref, lo_name)[:, ids], err_msg=name)
        np.testing.assert_array_equal(got[:, 1:2 * m:2], getattr(ref, hi_name)[:, ids], err_msg=name)


def _scene(kind: str) -> np.ndarray:
    """Triangles (n, 3, 3) with many exact subtrees: random, coplanar, duplicated, zero-area."""
    rng = np.random.default_rng(7)
    v = rng.random((6000, 1, 3)) + rng.normal(size=(6000, 3, 3)) * 0.01
    if kind == "coplanar":
        v[:, :, 1] = np.round(v[:, :, 1] * 8) / 8
    elif kind == "duplicates":
        v[3000:] = v[:3000]
    elif kind == "zero_area":
        v[::2, 2] = v[::2, 1]
    return v.astype(F32)


@pytest.mark.parametrize("kind", ["random", "coplanar", "duplicates", "zero_area"])
def test_job_roots_split_as_the_one_node_chooser(kind):
    # Each exact subtree's root, built from job-local data, against choose_split_exact on
    # the same triangles (numpy-prepared data, the node's own numbering).
    from rcddk.kdtree import choose_split_exact, jobs
    from rcddk.kdtree.bounds import bounds_kernel, check_vertices, root_box
    from rcddk.kdtree.upper import build_upper

    lo, hi, smin, smax = bounds_kernel(check_vertices(_scene(kind)))
    root = np.concatenate(root_box(smin, smax)).astype(F32)
    _, _, job_ids, job_off, job_n, job_box, _ = build_upper(lo, hi, np.arange(lo.shape[1], dtype=np.int32),
                                                            root, 0, -1)
    assert len(job_n) > 10
    (axis, split, _, _), _, jn_nodes, _, _ = jobs.exact_jobs(lo, hi, job_ids, job_off, job_n, job_box,
                                                             0, len(job_n))
    first = np.concatenate([[0], np.cumsum(jn_nodes)[:-1]])
    for j in range(len(job_n)):
        ids = job_ids[job_off[j]:job_off[j] + job_n[j]]
        ch = choose_split_exact(lo[:, ids].T, hi[:, ids].T, job_box[j, :3], job_box[j, 3:])
        k = first[j]
        if ch.axis < 0:
            assert axis[k] == 3
        else:
            assert (axis[k], split[k]) == (ch.axis, F32(ch.position)), j

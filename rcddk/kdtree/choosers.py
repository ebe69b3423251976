"""The builder's split choosers run on one node, with everything they looked at.

For tests and tools: the same kernels the builder runs (binned.choose_binned /
classify_binned, exact.choose_exact / classify_exact), on given quantised bounds and a box,
returning the choice with the per-axis bests, the counts and every triangle's side.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .binned import N_PLANES, choose_binned, classify_binned
from .bounds import Prepared, prepare, quantise_bits
from .cost import LEFT, RIGHT, leaf_cost
from .exact import choose_exact, classify_exact, sort_events


@dataclass(frozen=True)
class SplitChoice:
    """The split a chooser picks for one node.

    axis: 0..2, or -1 for a leaf; position: stored split value; cost, leaf_cost: float32;
    n_left, n_right: child counts from the classification; axis_cost, axis_position (3,):
    each evaluated axis' best (NaN if not evaluated); side: (n,) 1 left, 2 right, 3 both
    per input triangle (None for a leaf). Exact only: flag, triangle (chosen event's
    triangle, index into the input), is_end, sweep_left, sweep_right (the sweep's counts).
    Binned only: counts (3, 15, 2) N_L, N_R per plane of each evaluated axis.
    """

    axis: int
    position: float
    cost: float
    leaf_cost: float
    n_left: int
    n_right: int
    axis_cost: np.ndarray
    axis_position: np.ndarray
    side: np.ndarray | None
    flag: int = -1
    triangle: int = -1
    is_end: bool = False
    sweep_left: int = -1
    sweep_right: int = -1
    counts: np.ndarray | None = None


def _node_inputs(lo_q: np.ndarray, hi_q: np.ndarray, box_min: np.ndarray,
                 box_max: np.ndarray) -> tuple[Prepared, np.ndarray, int]:
    lo_q = np.asarray(lo_q, np.float32).reshape(-1, 3)
    hi_q = np.asarray(hi_q, np.float32).reshape(-1, 3)
    prep = prepare(quantise_bits(lo_q), quantise_bits(hi_q))
    box = np.concatenate([np.asarray(box_min, np.float32), np.asarray(box_max, np.float32)]).astype(np.float32)
    return prep, box, lo_q.shape[0]


def _per_event(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(3, 2n) array indexed by event id (exact module docstring) of per-bound arrays (3, n)."""
    return np.ascontiguousarray(np.stack([lo, hi], axis=2).reshape(3, -1))


def choose_split_binned(lo_q: np.ndarray, hi_q: np.ndarray, box_min: np.ndarray,
                        box_max: np.ndarray) -> SplitChoice:
    """The binned chooser (2.5, 2.6) on one node: triangles' quantised bounds (n, 3).

    Bounds are quantised again (a no-op for triangle_bounds output). Same code as the
    builder, N <= 8 is not special-cased here.
    """
    prep, box, n = _node_inputs(lo_q, hi_q, box_min, box_max)
    ids = np.arange(n, dtype=np.int32)
    q = np.empty(N_PLANES, np.float32)
    counts = np.zeros((3, N_PLANES, 2), np.int64)
    ac = np.empty(3, np.float32)
    ap = np.empty(3, np.float32)
    a, qv, c = choose_binned(prep.lo, prep.hi, ids, n, box, q, counts, ac, ap)
    lc = float(leaf_cost(n))
    if a < 0:
        return SplitChoice(-1, float("nan"), float(c), lc, n, 0, ac, ap, None, counts=counts)
    seg = np.empty(3 * n + 1, np.int32)
    seg[:n] = ids
    nl, nr = classify_binned(prep.lo[a], prep.hi[a], seg, 0, n, qv, np.empty(n + 1, np.int32))
    side = np.zeros(n, np.uint8)
    side[seg[n:n + nr]] |= RIGHT
    side[seg[n + nr:n + nr + nl]] |= LEFT
    return SplitChoice(int(a), float(qv), float(c), lc, int(nl), int(nr), ac, ap, side, counts=counts)


def choose_split_exact(lo_q: np.ndarray, hi_q: np.ndarray, box_min: np.ndarray,
                       box_max: np.ndarray) -> SplitChoice:
    """The exact-sweep chooser (2.5, 2.7) on one node, lists sorted as at a switch.

    Triangle indices (local index = input order) are 0..n-1.
    """
    prep, box, n = _node_inputs(lo_q, hi_q, box_min, box_max)
    pos, flag, ok, key = (_per_event(lo, hi) for lo, hi in ((prep.lo, prep.hi), (prep.flo, prep.fhi),
                                                            (prep.okl, prep.okh), (prep.klo, prep.khi)))
    lists = np.empty(6 * max(n, 1), np.int32)
    sort_events(key, flag, n, lists, 0)
    ac = np.empty(3, np.float32)
    ap = np.empty(3, np.float32)
    a, p, f, t, is_end, snl, snr, c = choose_exact(pos, flag, ok, lists, 0, n, box, ac, ap)
    lc = float(leaf_cost(n))
    if a < 0:
        return SplitChoice(-1, float("nan"), float(c), lc, n, 0, ac, ap, None)
    side = np.zeros(max(n, 1), np.uint8)
    cl, cr = classify_exact(pos, flag, a, lists, 2 * a * n, n, p, f, t, is_end, snl, snr, side)
    return SplitChoice(int(a), float(p), float(c), lc, int(cl), int(cr), ac, ap, side[:n].copy(),
                       flag=int(f), triangle=int(t), is_end=bool(is_end), sweep_left=int(snl),
                       sweep_right=int(snr))

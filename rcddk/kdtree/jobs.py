"""The exact-sweep subtrees (docs/kdtree.md, step 2.7) and the thread pool that builds them.

The jobs of the upper builder are independent of each other; contiguous ranges of them run
on a thread pool while the numba worker releases the GIL, and so do the binned subtrees
below the root's first levels (build_parts). No numba ``prange``: its OpenMP workers spin
after a parallel region and compete with the job threads on a small shared machine. The
output is identical for any thread count.
"""
from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from numba import njit

from rchal.spec.records import AXIS_LEAF

from .cost import MAX_LEAF, MAX_TDN
from .exact import choose_exact, classify_exact, gather_bounds, leaf_triangles, sort_events, split_events
from .stack import (
    INDEX, grow, has_room, make_room, new_nodes, new_stack, no_progress, open_node, push_children,
    trim_nodes,
)
from .upper import SUB, build_upper, splice_subtrees

THREADS = max(1, min(4, os.cpu_count() or 1))
"""Threads for the exact subtrees (numba nogil); the result does not depend on it."""


@njit(cache=True, nogil=True)
def exact_jobs(lo, hi, job_ids, job_off, job_n, job_box, j0, j1):
    """Exact-sweep subtrees of jobs j0..j1-1, each in pre-order from local index 0.

    Per job: its triangles' bounds gathered into job-local arrays (local triangle numbers,
    see exact) and the events sorted once; each node's three event lists are a block of 6n
    event ids on a LIFO buffer, children written above the parent (right block, then left block),
    filtered in order from the parent's lists. Index fields are job-local (right child =
    local node index, leaf = local list index). Returns the nodes of all jobs concatenated,
    the lists, per-job node and list counts, and the number of guard leaves.
    The inner loop builds nodes while every array has room for the next node's worst case
    (one node, two stack rows, n + 1 list entries, 18n + 1 events from its offset: its
    children's lists hold at most 2n events each); the outer loop grows them, so the inner
    loop reassigns no array (numba would count references to it on every node, see stack).
    """
    axis, split, ints, boxes = new_nodes()
    lists = np.empty(64, np.int32)
    jn_nodes = np.zeros(j1 - j0, np.int64)
    jn_lists = np.zeros(j1 - j0, np.int64)
    n_nodes = 0
    n_list = 0
    guard = 0

    eseg = np.empty(6 * MAX_TDN * 16, np.int32)
    side = np.zeros(MAX_TDN, np.uint8)
    pos = np.empty((3, 2 * MAX_TDN), np.float32)
    flag = np.empty((3, 2 * MAX_TDN), np.uint8)
    ok = np.empty((3, 2 * MAX_TDN), np.bool_)
    key = np.empty((3, 2 * MAX_TDN), np.uint32)
    axis_cost = np.empty(3, np.float32)
    axis_pos = np.empty(3, np.float32)
    box = np.empty(6, np.float32)

    for j in range(j0, j1):
        node_base = n_nodes
        list_base = n_list
        n0 = job_n[j]
        ids0 = job_ids[job_off[j]:job_off[j] + n0]
        eseg = grow(eseg, 6 * n0)
        gather_bounds(lo, hi, ids0, n0, pos, flag, ok, key)
        sort_events(key, flag, n0, eseg, 0)
        s_int, s_box = new_stack(n0, job_box[j])
        sp = 1
        need_list = 0
        need_ev = 0
        while sp > 0:
            while sp > 0:
                n = s_int[sp - 1, 1]
                need_list = n_list + n + 1
                need_ev = s_int[sp - 1, 0] + 18 * n + 1
                if not (has_room(axis, s_int, n_nodes, sp) and need_list <= lists.shape[0]
                        and need_ev <= eseg.shape[0]):
                    break
                sp -= 1
                cur = n_nodes
                off, n, depth = open_node(s_int, s_box, sp, split, ints, boxes, cur, node_base, box)
                n_nodes += 1
                a = -1
                if n > MAX_LEAF:
                    a, p, f, ts, is_end, snl, snr, c = choose_exact(pos, flag, ok, eseg, off, n, box,
                                                                    axis_cost, axis_pos)
                if a >= 0:
                    nl, nr = classify_exact(pos, flag, a, eseg, off + 2 * a * n, n, p, f, ts, is_end,
                                            snl, snr, side)
                    if no_progress(box, a, p, n, nl, nr):
                        a = -1
                        guard += 1
                if a < 0:
                    leaf_triangles(eseg, off, n, ids0, lists, n_list)
                    axis[cur] = AXIS_LEAF
                    ints[cur, INDEX] = n_list - list_base
                    n_list += n
                    continue
                axis[cur] = a
                split[cur] = p
                top = off + 6 * n
                split_events(eseg, off, n, top, nl, nr, side)
                sp = push_children(s_int, s_box, sp, cur, depth, box, a, p, top, nr, top + 6 * nr, nl)
            if sp > 0:
                axis, split, ints, boxes, s_int, s_box = make_room(axis, split, ints, boxes, s_int,
                                                                   s_box, n_nodes, sp)
                lists = grow(lists, need_list)
                eseg = grow(eseg, need_ev)
        jn_nodes[j - j0] = n_nodes - node_base
        jn_lists[j - j0] = n_list - list_base
    return (trim_nodes(axis, split, ints, boxes, n_nodes), lists[:n_list].copy(), jn_nodes,
            jn_lists, guard)


_EXECUTOR: ThreadPoolExecutor | None = None
_EXECUTOR_THREADS = 0


def _executor(threads: int) -> ThreadPoolExecutor:
    """The module's thread pool of ``threads`` threads (made again when THREADS changes)."""
    global _EXECUTOR, _EXECUTOR_THREADS
    if _EXECUTOR is None or _EXECUTOR_THREADS != threads:
        if _EXECUTOR is not None:
            _EXECUTOR.shutdown(wait=False)
        _EXECUTOR = ThreadPoolExecutor(max_workers=threads, thread_name_prefix="kdtree")
        _EXECUTOR_THREADS = threads
    return _EXECUTOR


def _submit(ex: ThreadPoolExecutor, lo: np.ndarray, hi: np.ndarray, job_arrays: tuple, j0: int, j1: int,
            pieces: int, entry: int) -> list[tuple]:
    """exact_jobs of jobs j0..j1-1 of ``job_arrays`` (job ids, offsets, counts, boxes) in up to
    ``pieces`` contiguous ranges of about equal triangle counts, submitted to ex; per range
    (entry, its jobs counted from j0, future), so that the caller can number the jobs from
    the first job of the upper tree's job entry ``entry`` once it knows it."""
    if j1 <= j0:
        return []
    pieces = max(1, min(j1 - j0, pieces))
    cum = np.cumsum(job_arrays[2][j0:j1])
    cuts = [0] + [int(np.searchsorted(cum, cum[-1] * w / pieces)) for w in range(1, pieces)] + [j1 - j0]
    return [(entry, a, b, ex.submit(exact_jobs, lo, hi, *job_arrays, j0 + a, j0 + b))
            for a, b in zip(cuts[:-1], cuts[1:]) if b > a]


def _subtree(ex: ThreadPoolExecutor, lo: np.ndarray, hi: np.ndarray, ids: np.ndarray, box: np.ndarray,
             depth: int, pieces: int, entry: int) -> tuple[tuple, int, list[tuple]]:
    """The binned subtree of a SUB placeholder (job entry ``entry``: triangles ids, its box
    and depth), run on the pool: (its nodes, list and number of jobs; its guard leaves; its
    jobs submitted to ex in up to ``pieces`` ranges, see _submit). The worker submits them
    itself, so that the threads need not wait for the caller to wake up and do it."""
    s_nodes, s_lists, s_ids, s_off, s_n, s_box, guard = build_upper(lo, hi, ids, box, depth, -1)
    return (s_nodes, s_lists, len(s_n)), guard, _submit(ex, lo, hi, (s_ids, s_off, s_n, s_box), 0, len(s_n),
                                                        pieces, entry)


def build_parts(lo: np.ndarray, hi: np.ndarray,
                root: np.ndarray) -> tuple[tuple, np.ndarray, list[tuple], list[tuple[int, int]], int]:
    """The binned upper tree and the exact subtrees of the (3, N) bounds lo, hi and root box.

    Returns the upper nodes and list, exact_jobs' results in job order, the job range
    (j0, j1) of each (contiguous, in the upper tree's pre-order, as assemble.splice takes
    them) and the guard leaves. With THREADS > 1 the upper tree stops at the smallest
    depth d with 2^d >= THREADS (1 for two threads, 2 for three or four), its binned
    subtrees there are built on the thread pool and each one's jobs are submitted as it is
    done (by its worker), in ranges of about equal triangle counts (about four per thread
    over the whole tree, so a thread slowed down by other load does not hold up the rest):
    the serial part is the root's few levels. The result does not depend on the thread
    count.
    """
    threads = max(1, int(THREADS))
    n_tri = lo.shape[1]
    sub_depth = (threads - 1).bit_length() if threads > 1 else -1
    top, t_lists, job_ids, job_off, job_n, job_box, guard = build_upper(
        lo, hi, np.arange(n_tri, dtype=np.int32), root, 0, sub_depth)
    job_arrays = (job_ids, job_off, job_n, job_box)
    if threads == 1:
        return top, t_lists, [exact_jobs(lo, hi, *job_arrays, 0, len(job_n))], [(0, len(job_n))], guard
    ex = _executor(threads)
    entries = [int(e) for e in top[2][top[0] == SUB, INDEX]]
    per_tri = 4 * threads / max(1, n_tri)
    subs = [ex.submit(_subtree, ex, lo, hi, job_ids[job_off[e]:job_off[e] + job_n[e]], job_box[e], sub_depth,
                      int(np.ceil(per_tri * job_n[e])), e) for e in entries]
    pending = []
    bounds = [-1, *entries, len(job_n)]
    for s, t in zip(bounds[:-1], bounds[1:]):      # the top tree's own jobs, between its SUBs
        pending += _submit(ex, lo, hi, job_arrays, s + 1, t, int(np.ceil(per_tri * job_n[s + 1:t].sum())), s + 1)
    done = []
    for f in subs:
        sub, s_guard, s_pending = f.result()
        done.append(sub)
        guard += s_guard
        pending += s_pending
    upper, u_lists, first = splice_subtrees(top, t_lists, len(job_n), done)
    ranges = sorted(((int(first[e]) + a, int(first[e]) + b, f) for e, a, b, f in pending), key=lambda r: r[0])
    if not ranges:
        return upper, u_lists, [exact_jobs(lo, hi, *job_arrays, 0, 0)], [(0, 0)], guard
    return upper, u_lists, [f.result() for _, _, f in ranges], [(a, b) for a, b, _ in ranges], guard

"""The exact-sweep subtrees (docs/kdtree.md, step 2.7) and the thread pool that builds them.

The jobs of the upper builder are independent of each other; contiguous ranges of them run
on a thread pool while the numba worker releases the GIL. No numba ``prange``: its OpenMP
workers spin after a parallel region and compete with the job threads on a small shared
machine. The output is identical for any thread count.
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


def run_jobs(args: tuple) -> tuple[list[tuple], list[tuple[int, int]]]:
    """Build the exact subtrees of exact_jobs' arguments args (without j0, j1).

    Contiguous job ranges of about equal triangle counts (four per thread, so a thread
    slowed down by other load does not hold up the rest) run on a thread pool of THREADS
    threads; returns exact_jobs' results in job order and the job range (j0, j1) of each.
    """
    job_n = args[4]
    n_jobs = len(job_n)
    threads = max(1, int(THREADS))
    if threads == 1 or n_jobs < 2:
        return [exact_jobs(*args, 0, n_jobs)], [(0, n_jobs)]
    pieces = min(n_jobs, 4 * threads)
    cum = np.cumsum(job_n)
    cuts = [0] + [int(np.searchsorted(cum, cum[-1] * w / pieces)) for w in range(1, pieces)] + [n_jobs]
    ranges = [(a, b) for a, b in zip(cuts[:-1], cuts[1:]) if b > a]
    global _EXECUTOR, _EXECUTOR_THREADS
    if _EXECUTOR is None or _EXECUTOR_THREADS != threads:
        if _EXECUTOR is not None:
            _EXECUTOR.shutdown(wait=False)
        _EXECUTOR = ThreadPoolExecutor(max_workers=threads, thread_name_prefix="kdtree")
        _EXECUTOR_THREADS = threads
    futures = [_EXECUTOR.submit(exact_jobs, *args, a, b) for a, b in ranges]
    return [f.result() for f in futures], ranges

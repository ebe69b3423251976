"""What a second kernel thread gives a compute-bound numba loop on this machine, now.

The boards' speed-ups (bench/boards.py) are bounded by it: on a shared machine a vCPU can
run at a fraction of its speed for seconds at a time (another guest on the same core), and
two boards of one thread each can gain no more than the two vCPUs give together at that
moment. ``scaling()`` times the same loop of independent floating-point work (no memory
traffic, no shared data) on 1 and on ``n`` threads, best of ``repeat`` runs each, and returns
their ratio; bench/boards.py prints it with every round.

    .venv/bin/python -m bench.cores [--threads 2] [--repeat 5]
"""
from __future__ import annotations

import argparse
import time

import numba
import numpy as np
from numba import njit, prange

WORK = 1 << 22
"""Iterations of the loop: about 0.1 s on one thread of this machine."""


@njit(cache=True, parallel=True, nogil=True)
def _spin(n: int) -> float:
    """A sum of n independent terms, each a few dozen dependent float operations."""
    total = 0.0
    for i in prange(n):
        x = i * 1e-7
        for _ in range(16):
            x = x * 0.999 + 0.5 / (1.0 + x * x)
        total += x
    return total


def _best(threads: int, repeat: int) -> float:
    before = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        best = np.inf
        for _ in range(repeat):
            t = time.perf_counter()
            _spin(WORK)
            best = min(best, time.perf_counter() - t)
        return best
    finally:
        numba.set_num_threads(before)


def scaling(threads: int = 2, repeat: int = 3) -> float:
    """The loop's time on 1 thread over its time on ``threads`` (best of ``repeat`` each)."""
    threads = min(threads, numba.config.NUMBA_NUM_THREADS)
    _spin(1000)  # compiled (or loaded from the cache) before anything is timed
    return _best(1, repeat) / _best(threads, repeat)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(prog="python -m bench.cores", description=__doc__.splitlines()[0])
    p.add_argument("--threads", type=int, default=2, help="threads against one (default 2)")
    p.add_argument("--repeat", type=int, default=5, help="runs of each, the best taken (default 5)")
    args = p.parse_args(argv)
    print(f"{args.threads} threads against 1: {scaling(args.threads, args.repeat):.2f}x")


if __name__ == "__main__":
    main()

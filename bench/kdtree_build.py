"""Benchmark of the host kd-tree builder (rcddk.kdtree.build_kdtree).

Prints the numba start-up cost (cold compile into an empty cache, and load from a warm
cache, each in a fresh interpreter) and, for 10k, 64k and 256k triangles of two scenes
(random small triangles in a box, a tessellated bumpy sphere), the best build time of a
few runs (compile excluded) with the tree statistics.

    .venv/bin/python bench/kdtree_build.py [--runs 5]

Targets (issue 16, the hardware tree builder's figure): 64k random triangles in <= 20 ms
and the 64k sphere in <= 40 ms on a 2-core machine.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from rcddk.kdtree import build_kdtree, jobs  # noqa: E402

SIZES = (10_000, 65_536, 262_144)


def random_triangles(n: int, seed: int = 1) -> np.ndarray:
    """n small random triangles (edge ~ 1/200 of the box) in the unit box."""
    rng = np.random.default_rng(seed)
    c = rng.random((n, 1, 3))
    return (c + rng.normal(size=(n, 3, 3)) * 0.005).astype(np.float32)


def sphere_mesh(n: int, seed: int = 2) -> np.ndarray:
    """A UV sphere of about n triangles with a bumpy radius (a closed, well-shaped mesh)."""
    stacks = max(2, int(round(np.sqrt(n / 4))))
    slices = 2 * stacks
    th = np.linspace(0, np.pi, stacks + 1)
    ph = np.linspace(0, 2 * np.pi, slices + 1)
    T, P = np.meshgrid(th, ph, indexing="ij")
    rng = np.random.default_rng(seed)
    r = 1.0 + 0.05 * np.sin(7 * T) * np.cos(5 * P) + 0.002 * rng.random(T.shape)
    pts = np.stack([r * np.sin(T) * np.cos(P), r * np.cos(T), r * np.sin(T) * np.sin(P)], -1)
    a, b = pts[:-1, :-1], pts[1:, :-1]
    c, d = pts[1:, 1:], pts[:-1, 1:]
    tris = np.concatenate([np.stack([a, b, c], -2).reshape(-1, 3, 3),
                           np.stack([a, c, d], -2).reshape(-1, 3, 3)])
    return tris[:n].astype(np.float32)


def startup_times() -> tuple[float, float]:
    """(cold compile, cached load): import + first build of a tiny scene, fresh interpreter."""
    code = ("import time, numpy as np; t = time.perf_counter(); "
            "from rcddk.kdtree import build_kdtree; "
            "build_kdtree(np.random.default_rng(0).random((50, 3, 3)).astype(np.float32)); "
            "print(time.perf_counter() - t)")
    out = []
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for _ in range(2):
            r = subprocess.run([sys.executable, "-c", code], env=env, cwd=ROOT, check=True,
                               capture_output=True, text=True)
            out.append(float(r.stdout.split()[-1]))
    return out[0], out[1]


def best_of(v: np.ndarray, runs: int, threads: int):
    """Best wall time of `runs` builds with `threads` job threads, the CPU time of that run
    (all threads) and the tree."""
    saved = jobs.THREADS
    jobs.THREADS = threads
    try:
        best, cpu, tree = float("inf"), 0.0, None
        for _ in range(runs):
            t, c = time.perf_counter(), time.process_time()
            tree = build_kdtree(v)
            dt, dc = time.perf_counter() - t, time.process_time() - c
            if dt < best:
                best, cpu = dt, dc
        return best, cpu, tree
    finally:
        jobs.THREADS = saved


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7, help="builds per case, best is reported")
    ap.add_argument("--no-startup", action="store_true", help="skip the compile measurements")
    args = ap.parse_args()

    if not args.no_startup:
        cold, cached = startup_times()
        print(f"numba start-up (import + first tiny build): cold compile {cold:.2f} s, "
              f"cached load {cached:.2f} s")
    build_kdtree(random_triangles(1000))          # load/compile outside the timings

    threads = jobs.THREADS
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs; "
          f"build = best wall time of {args.runs} (cpu = CPU time of that run, all threads)")
    print(f"{'scene':<7} {'triangles':>9} {f'build ms ({threads} thr)':>17} {'cpu ms':>7} "
          f"{'1 thr ms':>8} {'nodes':>7} {'leaves':>7} {'mean leaf':>9} {'depth':>5} "
          f"{'list':>8} {'SAH':>7}")
    for name, make in (("random", random_triangles), ("sphere", sphere_mesh)):
        for n in SIZES:
            v = make(n)
            dt, cpu, tree = best_of(v, args.runs, threads)
            dt1, _, _ = best_of(v, args.runs, 1) if threads > 1 else (dt, cpu, tree)
            s = tree.stats
            print(f"{name:<7} {len(v):>9} {dt * 1e3:>17.1f} {cpu * 1e3:>7.1f} {dt1 * 1e3:>8.1f} "
                  f"{s.nodes:>7} {s.leaves:>7} {s.mean_leaf_size:>9.2f} {s.max_depth:>5} "
                  f"{s.list_entries:>8} {s.sah_cost:>7.1f}")

if __name__ == "__main__":
    main()

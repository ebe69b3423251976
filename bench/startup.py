"""Where a cold start goes: numba compile time per jitted function and per specialisation.

Each specialisation runs in a fresh interpreter with an empty numba cache folder (a temporary
``NUMBA_CACHE_DIR``) and renders the first frame of a guide example at 64x48 through the
whole stack (``RCFramework``, ``inproc://?precision=...``): ``guide_2_5_frustum_fov`` (one
triangle, no texture) for the texture unit compiled out, ``guide_c_earth`` (textured
sphere) for the kernels with the texture unit. The specialisations are the device kernels'
compile-time switches: the float type (float32 for f24 and f32, float64 for f64 and f24x),
the f24x switch (``fx``) and the texture unit (``tex``); f24 and f32 compile the same
kernels and are both run as a check. A listener on numba's ``numba:compile`` event (raised
for real compiles only, not for cache loads) records every compile with its nesting, so
each function's *own* time excludes the compiles of the functions it calls (inlined
helpers, ``inline="always"`` and ``@overload``, are part of their caller's time).

Printed: the per-function table (own seconds, and the ratio to the compile time of a
trivial numba function measured in the same child, so that a slower or busier machine
shows as a ratio), per specialisation the totals (import, the kd-tree builder's cold
first build in ``on_initialize``, the device compile in the first frame, and the process
wall time to the first frame), and the load average.

    .venv/bin/python -m bench.startup [--only f24 f64 ...] [--jobs 1] [--top 12] [--json FILE]

``--jobs 2`` runs two children at a time (quicker; each compile is then slower by the
other's load, which the ratio column absorbs only in part).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SIZE = (64, 48)
PLAIN, TEXTURED = "guide_2_5_frustum_fov", "guide_c_earth"
CASES = {
    "f24": ("f24", PLAIN), "f32": ("f32", PLAIN), "f64": ("f64", PLAIN), "f24x": ("f24x", PLAIN),
    "f24+tex": ("f24", TEXTURED), "f64+tex": ("f64", TEXTURED), "f24x+tex": ("f24x", TEXTURED),
}
"""name -> (precision, example)."""
TIMEOUT_S = 3600
MARK = "STARTUP-JSON "


# -- the child: one specialisation, cold -------------------------------------------------------
def _child(precision: str, example: str) -> dict:
    t_start = time.perf_counter()
    from numba import njit
    from numba.core import event

    records: list[dict] = []
    stack: list[dict] = []

    class Recorder(event.Listener):
        def on_start(self, ev):
            d = ev.data["dispatcher"]
            rec = {"fn": f"{d.py_func.__module__}.{d.py_func.__qualname__}",
                   "sig": ", ".join(str(a) for a in ev.data["args"]), "t0": time.perf_counter(),
                   "c0": time.thread_time(), "inner": 0.0, "inner_cpu": 0.0, "depth": len(stack)}
            stack.append(rec)

        def on_end(self, ev):
            rec = stack.pop()
            rec["total"] = time.perf_counter() - rec["t0"]
            rec["own"] = rec["total"] - rec["inner"]
            rec["cpu"] = time.thread_time() - rec["c0"]
            rec["own_cpu"] = rec["cpu"] - rec["inner_cpu"]
            if stack:
                stack[-1]["inner"] += rec["total"]
                stack[-1]["inner_cpu"] += rec["cpu"]
            records.append(rec)

    c0 = time.thread_time()

    @njit
    def trivial(x):
        return x + 1

    trivial(1)
    c_trivial = time.thread_time() - c0

    sys.path.insert(0, str(ROOT))
    with event.install_listener("numba:compile", Recorder()):
        t0 = time.perf_counter()
        from examples import example_class
        import rcapi  # noqa: F401  (the import: every dispatcher decorated, nothing compiled)
        t_import = time.perf_counter() - t0
        app = example_class(example)(width=SIZE[0], height=SIZE[1])
        run = app.run(frames=1, out_dir=None, device=f"inproc://?precision={precision}",
                      keep_images=False, log=lambda msg: None, compile_line=False)
    t_first = time.perf_counter() - t_start
    for r in records:
        del r["t0"], r["c0"], r["inner"], r["inner_cpu"]
    return {"precision": precision, "example": example, "trivial": c_trivial,
            "cpu": time.process_time(),
            "import": t_import, "init": run.init, "frame0": run.frames[0].total,
            "to_first_frame": t_first, "records": records}


# -- the parent ---------------------------------------------------------------------------------
def run_case(name: str) -> dict:
    precision, example = CASES[name]
    with tempfile.TemporaryDirectory(prefix="rcsdk-startup-") as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        t0 = time.perf_counter()
        p = subprocess.run([sys.executable, "-m", "bench.startup", "--child", precision, example],
                           cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           text=True, timeout=TIMEOUT_S)
        wall = time.perf_counter() - t0
    if p.returncode:
        raise RuntimeError(f"child {name} failed (exit {p.returncode}):\n{p.stderr[-4000:]}")
    line = next(ln for ln in p.stdout.splitlines() if ln.startswith(MARK))
    out = json.loads(line[len(MARK):])
    out["name"], out["wall"] = name, wall
    return out


def _group(fn: str) -> str:
    return "kd-tree" if fn.startswith("rcddk.") else ("device" if fn.startswith("rcdevice_sim.") else "other")


def tables(results: list[dict], top: int) -> str:
    """The three tables: per case, per function, per group. CPU seconds are the compiling
    thread's (numba compiles on one thread), so they hold on a machine shared with other
    work; wall seconds grow with the load."""
    lines = ["Per case, cold (compile = numba's compile events of the group, nested ones "
             "counted once; CPU s of the compiling thread, wall s in brackets):\n"]
    head = ("case", "trivial CPU ms", "import s", "kd-tree compile s", "init s",
            "device compile s", "frame 0 s", "to first frame s", "process CPU s", "ratio")
    rows = []
    for r in results:
        cpu, wall = defaultdict(float), defaultdict(float)
        for x in r["records"]:
            if x["depth"] == 0:
                cpu[_group(x["fn"])] += x["cpu"]
                wall[_group(x["fn"])] += x["total"]
        rows.append((r["name"], f"{1e3 * r['trivial']:.0f}", f"{r['import']:.1f}",
                     f"{cpu['kd-tree']:.1f} ({wall['kd-tree']:.1f})", f"{r['init']:.1f}",
                     f"{cpu['device']:.1f} ({wall['device']:.1f})", f"{r['frame0']:.1f}",
                     f"{r['to_first_frame']:.1f}", f"{r['cpu']:.1f}",
                     f"{(cpu['device'] + cpu['kd-tree']) / r['trivial']:.0f}"))
    lines.append(_markdown(head, rows))
    lines.append("\n(ratio: the CPU seconds of both compiles over the trivial function's compile "
                 "in the same child.)")
    lines.append(f"\nPer jitted function, own compile CPU time (callees excluded; inlined helpers "
                 f"are their caller's), the {top} largest of each case; ratio = own / trivial of "
                 f"the same child:\n")
    head = ("case", "function", "signature (abridged)", "own CPU s", "with callees CPU s",
            "own wall s", "ratio")
    rows = []
    for r in results:
        for x in sorted(r["records"], key=lambda x: -x["own_cpu"])[:top]:
            sig = x["sig"] if len(x["sig"]) <= 60 else x["sig"][:57] + "..."
            rows.append((r["name"], x["fn"], sig.replace("|", "/"), f"{x['own_cpu']:.1f}",
                         f"{x['cpu']:.1f}", f"{x['own']:.1f}", f"{x['own_cpu'] / r['trivial']:.0f}"))
    lines.append(_markdown(head, rows))
    lines.append("\nPer case and group: functions compiled and their own CPU seconds:\n")
    head = ("case", "device functions", "device CPU s", "kd-tree functions", "kd-tree CPU s")
    rows = []
    for r in results:
        n, s = defaultdict(int), defaultdict(float)
        for x in r["records"]:
            n[_group(x["fn"])] += 1
            s[_group(x["fn"])] += x["own_cpu"]
        rows.append((r["name"], str(n["device"]), f"{s['device']:.1f}", str(n["kd-tree"]),
                     f"{s['kd-tree']:.1f}"))
    lines.append(_markdown(head, rows))
    return "\n".join(lines)


def _markdown(head, rows) -> str:
    widths = [max(len(str(c)) for c in col) for col in zip(head, *rows)]

    def fmt(row):
        return "| " + " | ".join(str(c).ljust(w) for c, w in zip(row, widths)) + " |"

    return "\n".join([fmt(head), "|" + "|".join("-" * (w + 2) for w in widths) + "|"]
                     + [fmt(r) for r in rows])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m bench.startup", description=__doc__.splitlines()[0])
    p.add_argument("--only", nargs="+", choices=list(CASES), help="these cases (default all)")
    p.add_argument("--jobs", type=int, default=1, help="children at a time (default 1)")
    p.add_argument("--top", type=int, default=12, help="functions per case in the table")
    p.add_argument("--json", help="also write the raw records to this file")
    p.add_argument("--child", nargs=2, metavar=("PRECISION", "EXAMPLE"), help=argparse.SUPPRESS)
    a = p.parse_args(argv)
    if a.child:
        print(MARK + json.dumps(_child(*a.child)), flush=True)
        return 0
    names = a.only or list(CASES)
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=max(1, a.jobs)) as pool:
        results = list(pool.map(run_case, names))
    print(tables(results, a.top))
    print(f"\n{len(names)} cold children, {a.jobs} at a time, in {time.perf_counter() - t0:.0f} s; "
          f"load average {load0[0]:.1f} at the start, {os.getloadavg()[0]:.1f} at the end "
          f"({os.cpu_count()} cores)")
    if a.json:
        Path(a.json).write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

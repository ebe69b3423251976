"""``python -m rcdevice_sim warmup [--precision f24 f64 ...]``: compile the kernels ahead.

A cold start compiles the device kernels (per float type, per f24x switch, with and without
the texture unit: ``kernel_sets``) and the kd-tree builder; this command does it before the
first frame needs them, into the SDK's cache folder (``rcsdk.jitcache``), under one
updating line in the words of the compile line (``rcsdk.jitnotice``). Each set compiles in
its own process, two at a time (the machine class has 2 cores and numba compiles on one);
a set with the texture unit starts after the same variant's set without it (``after``):
they share every per-ray kernel but the frame loop and the texture unit's, which the later
set then loads from the cache (measured: f24's texture set 39 s of CPU alone, 23 s after
the plain set; docs/performance.md). Each child prints its CPU seconds, the compile's cost
whatever the load. numba saves a
cache entry by reading a function's index, adding the entry and writing the index back, so
two processes saving entries of one function at the same instant could pair an index entry
with the other's data file: the children take a file lock around each save
(``locked_saves``). A child that succeeds leaves a mark (``.warm-<spec>-<checkout>``) in the cache
folder; a mark there means the set is compiled for these sources (the folder is keyed by
them) in this checkout (the mark names it), so a second warmup starts no process and costs
about a second.

The device kernels compile on a frame of an empty scene (a one-leaf tree, no primitive) at
16 x 16 pixels, with ``SIMX.force_full`` set for the texture unit: numba compiles a
function whole whatever the data, and the frame goes through ``Device.run_frame``, so the
argument types are those of every real frame. Other packages add their own warmups to the
``rcsdk.warmup`` entry point group (rcddk: the kd-tree builder), found without importing
them, as the ``inproc://`` transport finds the device.

Also the describer of the compile line for the device kernels (``describe_kernels``).
"""
from __future__ import annotations

import argparse
import hashlib
import inspect
import os
import pathlib
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from importlib.metadata import entry_points

import numpy as np

from rcsdk.jitcache import ROOT
from rchal.spec.records import KD_NODE
from rchal.spec.registers import AST, CONFIG, CONTROL, SIMX, VARIANTS

WARM_SIZE = 16
WARM_MEMORY = 1 << 20
FB_ADDRESS = 0x10000
ENTRY_POINTS = "rcsdk.warmup"
JOBS = 2
TICK_S = 1.0
COMPILED = "compiled"
TIMEOUT_S = 1800
"""One compile takes minutes on a busy 2-core machine; a hung child must still end."""


def kernel_sets(precisions) -> list[tuple[str, bool]]:
    """The distinct (variant, texture unit) kernel sets the precisions need (f24 and f32 run
    the same float32 kernels, so one of them stands for both)."""
    from .device import VARIANT_MODES

    seen, out = set(), []
    for p in precisions:
        if p not in VARIANTS:
            raise ValueError(f"precision {p!r}: expected one of {', '.join(VARIANTS)}")
        ft, fx, _ = VARIANT_MODES[VARIANTS.index(p)]
        for tex in (False, True):
            key = (np.dtype(ft), fx, tex)
            if key not in seen:
                seen.add(key)
                out.append((p, tex))
    return out


def warm_frame(precision: str, texture: bool) -> None:
    """Render one frame of an empty scene on a fresh device (compiles its kernels)."""
    from .device import Device

    dev = Device(memory_bytes=WARM_MEMORY, precision=precision)
    regs = dev.regs
    for name, value in (("width", WARM_SIZE), ("height", WARM_SIZE), ("fb_stride", WARM_SIZE)):
        regs.set(CONTROL, name, value)
    regs.set(CONFIG, "framebuffer_0", FB_ADDRESS)
    regs.set(AST, "def_list_num", 1)
    regs.set(SIMX, "force_full", int(texture))
    dev.mem_write(0, KD_NODE.pack(axis=3).reshape(-1).view(np.uint8))
    dev.run_frame()
    err = regs.get(SIMX, "error_code")
    if err:
        raise RuntimeError(f"warmup frame for {precision} ended with SIMX.error_code {err} "
                           f"at {regs.get(SIMX, 'error_address'):#x}")


def describe_kernels(dispatcher, args: tuple) -> str:
    """The compile line's name for a device kernel: its variants and texture unit, read off
    the argument types (the float type of the arrays, the type of ``fx`` and ``tex``)."""
    from numba.core import types
    from .device import VARIANT_MODES

    flat, stack = [], list(args)
    while stack:
        t = stack.pop()
        if isinstance(t, types.BaseTuple):
            stack.extend(t.types)
        else:
            flat.append(t)
    floats = {np.dtype(str(t.dtype)) for t in flat
              if isinstance(t, types.Array) and isinstance(t.dtype, types.Float)}
    try:
        params = list(inspect.signature(dispatcher.py_func).parameters)
    except (TypeError, ValueError):
        params = []
    switch = {p: args[params.index(p)] for p in ("fx", "tex") if p in params[:len(args)]}
    text = "the device kernels"
    if len(floats) == 1 and "fx" in switch:
        fx_on = isinstance(switch["fx"], types.Integer)
        names = [VARIANTS[k] for k, (ft, fx, _) in VARIANT_MODES.items()
                 if np.dtype(ft) in floats and (fx is not None) == fx_on]
        text += " for " + " and ".join(names)
    if "tex" in switch and isinstance(switch["tex"], types.Integer):
        text += " with the texture unit"
    return text


def locked_saves(folder: str) -> None:
    """Make this process's numba cache saves take an exclusive lock on ``folder/.save-lock``
    (numba's index update is a read-modify-write of one file per function)."""
    import fcntl
    from numba.core import caching

    save = caching.IndexDataCacheFile.save
    lock_path = os.path.join(folder, ".save-lock")

    def locked(self, key, data):
        with open(lock_path, "a") as f:
            fcntl.flock(f, fcntl.LOCK_EX)
            try:
                return save(self, key, data)
            finally:
                fcntl.flock(f, fcntl.LOCK_UN)

    caching.IndexDataCacheFile.save = locked


def _child(spec: str) -> int:
    """One warmup in this process; prints COMPILED when numba compiled anything, and the
    process's CPU seconds (the compile's cost whatever the load of the machine)."""
    from numba.core import config
    from rcsdk.jitnotice import CompileCounter

    locked_saves(config.CACHE_DIR)
    with CompileCounter() as counter:
        if spec.startswith("device:"):
            precision, tex = spec[len("device:"):].split(",")
            warm_frame(precision, tex == "tex")
        else:
            _entry_points()[spec].load()()
    mark(config.CACHE_DIR, spec).touch()
    print(f"{COMPILED if counter.compiles else 'cached'} {time.process_time():.1f}")
    return 0


def mark(folder: str, spec: str, root: pathlib.Path = ROOT) -> pathlib.Path:
    """The file that says ``spec`` is warm in the cache ``folder`` for the checkout ``root``:
    two checkouts of the same sources share the folder, but numba keeps each source file's
    entries apart (by its path), so one checkout's warm kernels are not the other's."""
    where = hashlib.sha256(str(root).encode()).hexdigest()[:8]
    return pathlib.Path(folder) / f".warm-{spec.replace(':', '-').replace(',', '-')}-{where}"


def _entry_points() -> dict:
    return {ep.name: ep for ep in entry_points(group=ENTRY_POINTS)}


def jobs(precisions, device_only: bool = False) -> list[str]:
    """The child specs of a warmup: the kernel sets of ``precisions``, then the other
    packages' warmups (unless ``device_only``)."""
    specs = [f"device:{p},{'tex' if tex else 'notex'}" for p, tex in kernel_sets(precisions)]
    if not device_only:
        specs += sorted(_entry_points())
    return specs


def after(spec: str, specs: list[str]) -> str | None:
    """The spec of ``specs`` that ``spec`` waits for: a kernel set with the texture unit waits
    for the same variant's set without it, whose per-ray kernels it loads from the cache."""
    if spec.startswith("device:") and spec.endswith(",tex"):
        plain = spec[:-len(",tex")] + ",notex"
        if plain in specs:
            return plain
    return None


def label(spec: str) -> str:
    """What a child spec compiles, in the words of the compile line."""
    if not spec.startswith("device:"):
        return getattr(_entry_points()[spec].load(), "label", spec)
    from .device import VARIANT_MODES

    precision, tex = spec[len("device:"):].split(",")
    ft, fx, _ = VARIANT_MODES[VARIANTS.index(precision)]
    names = [VARIANTS[k] for k, (t, f, _) in VARIANT_MODES.items() if t == ft and f is fx]
    return f"the device kernels for {' and '.join(names)}" + (
        " with the texture unit" if tex == "tex" else "")


def run(specs: list[str], parallel: int = JOBS, show=None) -> int:
    """Run each spec in its own process, ``parallel`` at a time in the order ``after`` allows,
    under one updating line (``show(text, final)``, default stderr) that names what is
    compiling; a line per finished child. Returns the number of failed children."""
    from numba.core import config
    from rcsdk.jitnotice import terminal_writer

    show = show if show is not None else terminal_writer()
    running: dict[str, float] = {}
    lock = threading.Lock()
    done = threading.Event()
    t0 = time.perf_counter()

    def line() -> str:
        names = ", ".join(label(s) for s in running)
        return (f"compiling {names} (first run only, cached in {config.CACHE_DIR}) "
                f"{time.perf_counter() - t0:.0f} s")

    def one(spec: str) -> int:
        with lock:
            running[spec] = time.perf_counter()
        try:
            p = subprocess.run([sys.executable, "-m", "rcdevice_sim", "warmup", "--child", spec],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               timeout=TIMEOUT_S)
            rc, out, err = p.returncode, p.stdout, p.stderr
        except subprocess.TimeoutExpired:
            rc, out, err = -1, "", f"no end after {TIMEOUT_S} s"
        with lock:
            dt = time.perf_counter() - running.pop(spec)
            words = (out.split() or ["?", "?"])[-2:]
            what = ("compiled" if words[0] == COMPILED else "found in the cache") if rc == 0 else "FAILED"
            show(f"{label(spec)}: {what} in {dt:.1f} s (CPU {words[-1]} s)"
                 + ("" if rc == 0 else f"\n{err.strip()}"), True)
        return rc

    def tick() -> None:
        while not done.wait(TICK_S):
            with lock:
                if running:
                    show(line(), False)

    ticker = threading.Thread(target=tick, name="warmup-line", daemon=True)
    ticker.start()
    try:
        codes = _schedule(specs, max(1, parallel), one)
    finally:
        done.set()
        ticker.join()
    return sum(rc != 0 for rc in codes)


def _schedule(specs: list[str], parallel: int, one) -> list[int]:
    """Run ``one(spec)`` for every spec on ``parallel`` threads, each once the spec it waits
    for (``after``) has ended (a failed one too: the later set then compiles whole). Of the
    ready specs, one that another waits for goes first, then the order of ``specs``.
    Returns the codes in the order of ``specs``."""
    cond = threading.Condition()
    pending = list(specs)
    ended: set[str] = set()
    codes: dict[str, int] = {}

    def ready() -> str | None:
        waited_for = {after(s, specs) for s in pending}
        free = [s for s in pending if after(s, specs) in (None, *ended)]
        return next((s for s in free if s in waited_for), free[0] if free else None)

    def worker() -> None:
        while True:
            with cond:
                while pending and (spec := ready()) is None:
                    cond.wait()
                if not pending:
                    return
                pending.remove(spec)
            rc = -1
            try:
                rc = one(spec)
            finally:
                with cond:
                    codes[spec] = rc
                    ended.add(spec)
                    cond.notify_all()

    with ThreadPoolExecutor(max_workers=parallel) as pool:
        for f in [pool.submit(worker) for _ in range(parallel)]:
            f.result()
    return [codes[s] for s in specs]


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="python -m rcdevice_sim warmup", description=__doc__.splitlines()[0])
    p.add_argument("--precision", nargs="+", default=["f24"], choices=VARIANTS,
                   help="the variants to compile (default f24; f24 and f32 share kernels)")
    p.add_argument("--device-only", action="store_true",
                   help="only the device kernels, not the other packages' warmups")
    p.add_argument("--jobs", type=int, default=JOBS, help=f"processes at a time (default {JOBS})")
    p.add_argument("--child", help=argparse.SUPPRESS)
    a = p.parse_args(argv)
    if a.child:
        return _child(a.child)
    from numba.core import config

    t0 = time.perf_counter()
    specs = jobs(a.precision, a.device_only)
    pending = [s for s in specs if not mark(config.CACHE_DIR, s).exists()]
    if not pending:
        print(f"warmup: the {len(specs)} kernel sets are in the cache {config.CACHE_DIR}",
              file=sys.stderr)
        return 0
    failed = run(pending, a.jobs)
    print(f"warmup done in {time.perf_counter() - t0:.1f} s" + (f", {failed} failed" if failed else ""),
          file=sys.stderr)
    return 1 if failed else 0

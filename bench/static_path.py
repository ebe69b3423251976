"""The static path through the whole stack, broken down, and a dynamic block rebuilt every frame.

Static: 64k triangles (a UV sphere with normals) drawn with one rcDrawArrays between
rcStaticSceneBegin/End, then the first rcFinish at 64x64: the time from rcDrawArrays to the
end of that rcFinish, split into primitive assembly in rcapi (rcDrawArrays), the kd-tree
build, the encoders (triangle and primitive-info records), the upload (region writes), the
rest of rcStaticSceneEnd, and in the first frame the device's decode of the new records
(rcdevice_sim's SceneDecoder.decode), the rest of the render (kernels) and the readback.
Dynamic: a 10k-triangle block (an "Earth" sphere turning and a small sphere moving through
the view) drawn every frame outside the static scene: per frame assembly, build, encode,
upload, decode, render. The stage times come from the driver's FrameTimes and from timing
wrappers around the named functions (wall time, no profiler); a second pass under cProfile
lists where the time of rcapi's assembly and of the device's decode goes, function by
function, for the owners of those files.

    NUMBA_CACHE_DIR=.numba_cache .venv/bin/python -m bench.static_path [--runs 5] [--frames 20]
"""
from __future__ import annotations

import argparse
import cProfile
import contextlib
import math
import os
import pstats
import time
from collections import defaultdict

import numpy as np

STATIC_TRIANGLES = 65_536
DYNAMIC_EARTH = 9_000
DYNAMIC_MOVER = 1_000


def uv_sphere(n: int, radius: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exactly ``n`` triangles of a UV sphere as unindexed (3n, 3) positions, normals, (3n, 2) uvs."""
    stacks = max(2, math.ceil(math.sqrt(n / 4)))
    slices = 2 * stacks
    th = np.linspace(0, np.pi, stacks + 1)
    ph = np.linspace(0, 2 * np.pi, slices + 1)
    t, p = np.meshgrid(th, ph, indexing="ij")
    nrm = np.stack([np.sin(t) * np.cos(p), np.cos(t), np.sin(t) * np.sin(p)], -1)
    uv = np.stack([p / (2 * np.pi), 1 - t / np.pi], -1)

    def quads(a):
        q = (a[:-1, :-1], a[1:, :-1], a[1:, 1:], a[:-1, 1:])
        return np.concatenate([np.stack([q[0], q[1], q[2]], -2).reshape(-1, 3, a.shape[-1]),
                               np.stack([q[0], q[2], q[3]], -2).reshape(-1, 3, a.shape[-1])])

    if 2 * stacks * slices < n:
        raise ValueError(f"sphere of {stacks}x{slices} has fewer than {n} triangles")
    n3, u3 = quads(nrm)[:n].reshape(-1, 3), quads(uv)[:n].reshape(-1, 2)
    return ((n3 * radius).astype(np.float32), n3.astype(np.float32), u3.astype(np.float32))


class StageTimer:
    """Wall and process CPU time spent in named functions, through wrappers installed for a
    ``with`` block (``totals`` and ``cpu``, seconds per stage)."""

    def __init__(self) -> None:
        self.totals: dict[str, float] = defaultdict(float)
        self.cpu: dict[str, float] = defaultdict(float)

    def reset(self) -> None:
        self.totals.clear()
        self.cpu.clear()

    @contextlib.contextmanager
    def wrapping(self, targets: dict[str, list[tuple[object, str]]]):
        """``targets``: stage -> [(owner, attribute)]; each callable is wrapped, then restored."""
        saved = []
        for stage, places in targets.items():
            for owner, attr in places:
                fn = getattr(owner, attr)
                saved.append((owner, attr, fn))
                setattr(owner, attr, self._timed(stage, fn))
        try:
            yield self
        finally:
            for owner, attr, fn in reversed(saved):
                setattr(owner, attr, fn)

    def _timed(self, stage: str, fn):
        totals, cpu = self.totals, self.cpu

        def wrapper(*args, **kwargs):
            t, c = time.perf_counter(), time.process_time()
            try:
                return fn(*args, **kwargs)
            finally:
                totals[stage] += time.perf_counter() - t
                cpu[stage] += time.process_time() - c
        return wrapper


def _targets() -> dict[str, list[tuple[object, str]]]:
    import rcddk.driver as drv
    from rcddk.regions import Region
    from rcdevice_sim import scene as dscene
    if not hasattr(dscene, "SceneDecoder") or not hasattr(dscene.SceneDecoder, "decode"):
        raise RuntimeError("rcdevice_sim.scene.SceneDecoder.decode not found: the device's decode "
                           "entry point moved; update bench/static_path.py:_targets")
    return {"build": [(drv, "build_kdtree")],
            "encode": [(drv, "triangle_records"), (drv, "primitive_info_records")],
            "upload": [(Region, "write"), (Region, "ensure")],
            "decode": [(dscene.SceneDecoder, "decode")]}


def _setup_view(rc, w: int, h: int) -> None:
    rc.rcViewport(0, 0, w, h)
    rc.rcMatrixMode(rc.RC_PROJECTION)
    rc.rcLoadIdentity()
    rc.rcuPerspective(50.0, w / h, 0.1, 100.0)
    rc.rcMatrixMode(rc.RC_MODELVIEW)
    rc.rcLoadIdentity()
    rc.rcuLookAt(0, 0, 3.5, 0, 0, 0, 0, 1, 0)
    rc.rcEnable(rc.RC_LIGHTING)
    rc.rcEnable(rc.RC_LIGHT0)
    rc.rcLightfv(rc.RC_LIGHT0, rc.RC_POSITION, [2.0, 3.0, 4.0, 1.0])
    rc.rcLightfv(rc.RC_LIGHT0, rc.RC_DIFFUSE, [0.8, 0.8, 0.8, 1.0])


def _arrays(rc, pos, nrm, uv) -> None:
    rc.rcEnableClientState(rc.RC_VERTEX_ARRAY)
    rc.rcEnableClientState(rc.RC_NORMAL_ARRAY)
    rc.rcEnableClientState(rc.RC_TEXTURE_COORD_ARRAY)
    rc.rcVertexPointer(3, rc.RC_FLOAT, 0, pos)
    rc.rcNormalPointer(rc.RC_FLOAT, 0, nrm)
    rc.rcTexCoordPointer(2, rc.RC_FLOAT, 0, uv)


def _clock() -> np.ndarray:
    return np.array([time.perf_counter(), time.process_time()])


def _stages(timer: StageTimer) -> dict[str, np.ndarray]:
    return {k: np.array([timer.totals[k], timer.cpu[k]]) for k in timer.totals}


def static_once(mesh, w: int, h: int, timer: StageTimer) -> dict[str, np.ndarray]:
    """One fresh context: rcDrawArrays .. end of the first rcFinish; per stage (wall, cpu) s."""
    import rcapi as rc
    pos, nrm, uv = mesh
    zero = np.zeros(2)
    with rc.Context(w, h):
        _setup_view(rc, w, h)
        rc.rcBindMaterial(1)
        rc.rcMaterialfv(rc.RC_FRONT_AND_BACK, rc.RC_AMBIENT_AND_DIFFUSE, [0.7, 0.6, 0.5, 1.0])
        _arrays(rc, pos, nrm, uv)
        rc.rcStaticSceneBegin()
        timer.reset()
        t0 = _clock()
        rc.rcDrawArrays(rc.RC_TRIANGLES, 0, len(pos))
        t1 = _clock()
        rc.rcStaticSceneEnd()
        t2 = _clock()
        static = _stages(timer)
        timer.reset()
        rc.rcFinish()
        t3 = _clock()
        if rc.rcGetError() != rc.RC_NO_ERROR:
            raise RuntimeError("the static scene's frame ended with an rc error")
        frame = _stages(timer)
    out = {"assembly (rcDrawArrays)": t1 - t0}
    for k in ("build", "encode", "upload"):
        out[f"rcStaticSceneEnd: {k}"] = static.get(k, zero)
    out["rcStaticSceneEnd: rest"] = (t2 - t1) - sum(static.values(), zero)
    out["first rcFinish: device decode"] = frame.get("decode", zero)
    out["first rcFinish: rest (kernels, registers, readback)"] = (t3 - t2) - frame.get("decode", zero)
    out["total rcDrawArrays .. first rcFinish"] = t3 - t0
    return out


def dynamic_frames(earth, mover, w: int, h: int, frames: int,
                   timer: StageTimer) -> list[dict[str, np.ndarray]]:
    """``frames`` frames of the dynamic block; per frame and stage (wall, cpu) seconds (cpu
    is NaN for the driver's FrameTimes entries, which are wall time only)."""
    import rcapi as rc
    rows = []
    zero, nan = np.zeros(2), float("nan")
    with rc.Context(w, h) as ctx:
        _setup_view(rc, w, h)
        for f in range(frames + 1):
            timer.reset()
            t0 = _clock()
            rc.rcPushMatrix()
            rc.rcRotatef(3.0 * f, 0, 1, 0)
            rc.rcBindMaterial(1)
            _arrays(rc, *earth)
            rc.rcDrawArrays(rc.RC_TRIANGLES, 0, len(earth[0]))
            rc.rcPopMatrix()
            rc.rcPushMatrix()
            rc.rcTranslatef(1.6 * math.cos(0.2 * f), 0.3, 1.6 * math.sin(0.2 * f))
            rc.rcBindMaterial(2)
            _arrays(rc, *mover)
            rc.rcDrawArrays(rc.RC_TRIANGLES, 0, len(mover[0]))
            rc.rcPopMatrix()
            t1 = _clock()
            rc.rcFinish()
            t2 = _clock()
            if rc.rcGetError() != rc.RC_NO_ERROR:
                raise RuntimeError(f"dynamic frame {f} ended with an rc error")
            if f == 0:
                continue            # the first frame allocates the regions: not a steady frame
            ft, st = ctx.driver.times, _stages(timer)
            decode = st.get("decode", zero)
            row = {"assembly (rcDrawArrays x2)": t1 - t0,
                   "kd-tree build": st.get("build", zero),
                   "encode": st.get("encode", zero),
                   "upload (FrameTimes)": np.array([ft.upload, nan]),
                   "device decode": decode,
                   "render without decode (FrameTimes)": np.array([ft.render - decode[0], nan]),
                   "readback (FrameTimes)": np.array([ft.readback, nan])}
            row["rest of rcFinish"] = np.array([(t2 - t1)[0] - sum(v[0] for k, v in row.items()
                                                                  if not k.startswith("assembly")),
                                                nan])
            row["total per frame"] = t2 - t0
            rows.append(row)
    return rows


def _profile_table(prof: cProfile.Profile, title: str, keep, limit: int = 12,
                   by_own: bool = False) -> list[str]:
    """The functions of a profile ``keep(file, name)`` selects, by cumulative (or own) time."""
    st = pstats.Stats(prof)
    total = max(st.total_tt, 1e-12)
    rows = []
    for (file, line, name), (_cc, nc, tt, ct, _callers) in st.stats.items():
        if keep(file, name):
            rows.append((tt if by_own else ct, ct, tt, nc,
                         f"{os.path.relpath(file) if os.path.isabs(file) else file}:{line}({name})"))
    rows.sort(reverse=True)
    out = [f"{title} (cProfile, run total {total * 1e3:.0f} ms; cum = with callees, own = itself)",
           f"  {'cum ms':>8} {'own ms':>8} {'calls':>7}  function"]
    for _key, ct, tt, nc, where in rows[:limit]:
        out.append(f"  {ct * 1e3:>8.1f} {tt * 1e3:>8.1f} {nc:>7}  {where}")
    return out


def profiles(mesh, w: int, h: int) -> list[str]:
    """cProfile of rcapi's assembly (one rcDrawArrays of the static mesh) and of the first
    rcFinish's decode (functions of rcdevice_sim/scene.py and the numpy calls under them)."""
    import rcapi as rc
    pos, nrm, uv = mesh
    lines = []
    with rc.Context(w, h):
        _setup_view(rc, w, h)
        _arrays(rc, pos, nrm, uv)
        rc.rcStaticSceneBegin()
        p = cProfile.Profile()
        p.enable()
        rc.rcDrawArrays(rc.RC_TRIANGLES, 0, len(pos))
        p.disable()
        lines += _profile_table(p, "assembly: rcDrawArrays of the static mesh",
                                lambda f, n: n != "<module>", limit=14)
        rc.rcStaticSceneEnd()
        p = cProfile.Profile()
        p.enable()
        rc.rcFinish()
        p.disable()
        lines += _profile_table(p, "first rcFinish: the device's decode (rcdevice_sim/scene.py)",
                                lambda f, n: "rcdevice_sim" in f and f.endswith("scene.py"))
        lines += _profile_table(p, "first rcFinish: every function, by own time",
                                lambda f, n: True, by_own=True)
    return lines


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="static runs (fresh contexts); best is shown")
    ap.add_argument("--frames", type=int, default=20, help="dynamic frames; median is shown")
    ap.add_argument("--size", default="64x64", help="frame size WxH")
    ap.add_argument("--no-profile", action="store_true", help="skip the cProfile tables")
    args = ap.parse_args(argv)
    w, h = (int(x) for x in args.size.split("x"))
    mesh = uv_sphere(STATIC_TRIANGLES)
    earth = uv_sphere(DYNAMIC_EARTH)
    mover = uv_sphere(DYNAMIC_MOVER, radius=0.25)
    timer = StageTimer()
    t_start = time.perf_counter()
    with timer.wrapping(_targets()):
        static_once(uv_sphere(2000), w, h, timer)      # numba loads, first allocations
        runs = [static_once(mesh, w, h, timer) for _ in range(args.runs)]
        dyn = dynamic_frames(earth, mover, w, h, args.frames, timer)
    total = "total rcDrawArrays .. first rcFinish"
    best = min(runs, key=lambda r: r[total][0])
    tot = best[total][0]
    print(f"bench/static_path.py  ({time.perf_counter() - t_start:.0f} s; load average "
          + " ".join(f"{x:.2f}" for x in os.getloadavg()) + f" on {os.cpu_count()} cpus)")
    print(f"static: {STATIC_TRIANGLES} triangles (vertex, normal, texcoord arrays), {w}x{h}, the "
          f"fastest of {args.runs} fresh contexts (target <= 100 ms); cpu = process CPU time, "
          f"all threads")
    width = max(len(k) for k in best)
    print(f"  {'stage':<{width}}  {'wall ms':>8}  {'share':>6}  {'cpu ms':>8}")
    for k, (wall, cpu) in best.items():
        print(f"  {k:<{width}}  {wall * 1e3:8.1f}  {100 * wall / tot:5.1f}%  {cpu * 1e3:8.1f}")
    n_dyn = DYNAMIC_EARTH + DYNAMIC_MOVER
    print(f"dynamic: {n_dyn} triangles drawn every frame ({DYNAMIC_EARTH} turning + "
          f"{DYNAMIC_MOVER} moving), {w}x{h}, median of {len(dyn)} frames")
    width = max(len(k) for k in dyn[0])
    print(f"  {'stage':<{width}}  {'wall ms':>8}  {'cpu ms':>8}")
    for k in dyn[0]:
        wall, cpu = np.median(np.array([r[k] for r in dyn]), axis=0)
        cpu_s = "-" if np.isnan(cpu) else f"{cpu * 1e3:.1f}"
        print(f"  {k:<{width}}  {wall * 1e3:8.1f}  {cpu_s:>8}")
    if not args.no_profile:
        for line in profiles(mesh, w, h):
            print(line)


if __name__ == "__main__":
    main()

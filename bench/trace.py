"""Ray casting throughput of the device model against Embree, on the same rays, in one run.

Scenes: a UV sphere of about 100k triangles filling most of an 800x480 view, and two
that a sphere is easy against (issue 16: the gain must not be one scene's): ``strips``,
about 100k long thin triangles (strips 100 times longer than wide, in rows at 30 degrees
across the view, the plane tilted away from the camera: a diagonal sliver's box is mostly
empty and overlaps its neighbours', so a split cuts many of them), and
``layers``, large depth complexity (40 parallel layers of small triangles, each covering a
tenth of its plane at random, so that a ray crosses about ten layers' worth of leaves
before its hit). Primary rays only, lighting off (the default light, shadows off, no
secondary rays). Measured (the sphere; the other two scenes the device f24 and Embree
rates and their ratio):
* this device (inproc, the f24 and f64 variants): Mrays/s of a frame (the device's own
  time: register latch, scene cache check, kernel, counters; not the readback);
* Embree (embreex, rtcIntersect per ray) on the very rays the device generates, in one
  thread and in 2 worker processes (embreex holds the GIL, so threads cannot run in
  parallel; each process builds its own scene, the timed section is the tracing only);
* the device with 4 point lights and shadows on (4 shadow rays per hit);
* first-frame times of f24 and then f64, cold (an empty NUMBA_CACHE_DIR in a temp dir,
  measured in a subprocess: mostly numba compiling the variant's kernels) and cached (a
  second subprocess on the same cache), and the import + scene setup before them (the
  kd-tree builder's own compile when cold).
The kd tree is the driver's (rcddk.kdtree.build_kdtree, the SAH builder). Every rate is the
best of several frames (the box may be shared: the load average is printed with the table).

    .venv/bin/python -m bench.trace [--quick]

The figures, dated, with the load they were taken under: docs/performance.md.
"""
from __future__ import annotations

import argparse
import math
import multiprocessing as mp
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

W, H = 800, 480


def sphere(n_target: int = 100_000) -> np.ndarray:
    n = int(math.sqrt(n_target / 2))
    th = np.linspace(0, np.pi, n + 1)
    ph = np.linspace(0, 2 * np.pi, n + 1)
    t, p = np.meshgrid(th, ph, indexing="ij")
    pts = np.stack([np.sin(t) * np.cos(p), np.cos(t), np.sin(t) * np.sin(p)], -1)
    a, b, c, d = pts[:-1, :-1], pts[1:, :-1], pts[1:, 1:], pts[:-1, 1:]
    tris = np.concatenate([np.stack([a, c, b], 2).reshape(-1, 3, 3),
                           np.stack([a, d, c], 2).reshape(-1, 3, 3)])
    area = np.linalg.norm(np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]), axis=1)
    return tris[area > 1e-12].astype(np.float32)


def strips(aspect: int = 100, length: float = 0.15) -> np.ndarray:
    """Long thin triangles: a plane tiled with strips ``length`` long and ``aspect`` times
    narrower (two triangles each), end to end in rows at 30 degrees across the view (rows
    offset by half a strip, like bricks), the plane tilted 40 degrees away: about 100k."""
    width = length / aspect
    u = np.array([math.cos(math.radians(30)), math.sin(math.radians(30))])   # along a strip
    v = np.array([-u[1], u[0]])                                                # across it
    rows = int(3.6 / width)
    per_row = int(4.4 / length)
    r, k = np.meshgrid(np.arange(rows) - rows / 2, np.arange(per_row) - per_row / 2, indexing="ij")
    start = ((k + 0.5 * (r % 2)) * length)[..., None] * u + (r * width)[..., None] * v
    start = start.reshape(-1, 2)
    q = np.stack([start, start + length * u, start + length * u + width * v, start + width * v], 1)
    keep = (np.abs(q[..., 0]) < 2.2).all(1) & (np.abs(q[..., 1]) < 1.8).all(1)
    q = q[keep]
    tilt = math.radians(40)
    pts = np.stack([q[..., 0], q[..., 1] * math.cos(tilt), -q[..., 1] * math.sin(tilt)], -1)
    return np.concatenate([pts[:, [0, 1, 2]], pts[:, [0, 2, 3]]]).astype(np.float32)


def layers(n_layers: int = 40, grid: int = 112, fill: float = 0.1, seed: int = 16) -> np.ndarray:
    """Small square cells (two triangles each) on ``n_layers`` planes z = 1 .. -1, a fraction
    ``fill`` of each plane's ``grid`` x ``grid`` cells kept at random: depth complexity."""
    rng = np.random.default_rng(seed)
    xs = np.linspace(-1.6, 1.6, grid + 1)
    ys = np.linspace(-1.0, 1.0, grid + 1)
    out = []
    for z in np.linspace(1.0, -1.0, n_layers):
        i, j = np.nonzero(rng.random((grid, grid)) < fill)
        x0, x1, y0, y1 = xs[i], xs[i + 1], ys[j], ys[j + 1]
        zz = np.full_like(x0, z)
        a, b = np.stack([x0, y0, zz], -1), np.stack([x1, y0, zz], -1)
        c, d = np.stack([x1, y1, zz], -1), np.stack([x0, y1, zz], -1)
        out += [np.stack([a, b, c], 1), np.stack([a, c, d], 1)]
    return np.concatenate(out).astype(np.float32)


def make_driver(tris, precision="f24", lights=0):
    import rcddk.driver as drv
    from rchal.hal import Hal
    from rchal.transports.inproc import InprocTransport
    from rcdevice_sim.device import Device
    from rcddk.scene import Camera, Light, Material, TriangleSet
    tree_name = "rcddk.kdtree.build_kdtree (SAH)"
    dev = Device(memory_bytes=256 << 20, precision=precision)
    d = drv.Driver(Hal(InprocTransport(dev)), W, H)
    near = 0.1
    vh = 2 * near * math.tan(math.radians(30))
    d.camera = Camera((0, 0, 2.6), (0, 0, 0), (0, 1, 0), near, vh * W / H, vh)
    d.options.shadow = lights > 0
    d.options.ray_bounce = 0
    d.set_material(0, Material((0.2, 0.2, 0.2), (0.8, 0.8, 0.8), (0, 0, 0)))
    if lights:
        d.lights = [Light(position=(3 * math.cos(k), 2.0, 3 * math.sin(k) + 1), ambient=(0.05,) * 3,
                          diffuse=(0.3, 0.3, 0.3)) for k in range(lights)]
    d.set_static(TriangleSet(tris))
    return d, dev, tree_name


def device_rate(d, frames=9):
    """(Mrays/s, s per frame) of the best of ``frames`` frames (after a warm-up frame)."""
    d.render()
    times = []
    for _ in range(frames):
        d.render()
        times.append(d.times.render)
    t = float(min(times))
    return W * H / t / 1e6, t


def primary_rays(d):
    """The device's primary rays, from its registers (ALGORITHMS 4.1)."""
    from rchal.spec.registers import CONTROL, OPTION
    dev = d.hal.transport.device
    opt = OPTION.unpack(dev.regs.block_words(OPTION))
    ctl = CONTROL.unpack(dev.regs.block_words(CONTROL))
    b = [np.array([opt[f"basis{i}_{c}"] for c in "xyz"], np.float64) for i in range(3)]
    xs, ys = np.meshgrid(np.arange(W), np.arange(H))
    dx = ctl["start_x"] + xs * ctl["pixel_size_x"]
    dy = ctl["start_y"] + ys * ctl["pixel_size_y"]
    dirs = dx[..., None] * b[0] + dy[..., None] * b[1] - opt["distance"] * b[2]
    dirs /= np.linalg.norm(dirs, axis=-1, keepdims=True)
    eye = np.array([opt["eye_x"], opt["eye_y"], opt["eye_z"]], np.float32)
    return (np.ascontiguousarray(np.broadcast_to(eye, (W * H, 3)), dtype=np.float32),
            np.ascontiguousarray(dirs.reshape(-1, 3), dtype=np.float32))


def _embree_worker(tris, o, dirs, barrier, out, k):
    from embreex import rtcore_scene as rtcs
    from embreex.mesh_construction import TriangleMesh
    scene = rtcs.EmbreeScene()
    TriangleMesh(scene, tris)
    scene.run(o[:1000], dirs[:1000])
    barrier.wait()
    t = time.perf_counter()
    scene.run(o, dirs)
    out[k] = time.perf_counter() - t


def embree_rates(tris, o, dirs, frames=3):
    from embreex import rtcore_scene as rtcs
    from embreex.mesh_construction import TriangleMesh
    scene = rtcs.EmbreeScene()
    TriangleMesh(scene, tris)
    scene.run(o[:1000], dirs[:1000])
    ts = []
    for _ in range(frames):
        t = time.perf_counter()
        ids = scene.run(o, dirs)
        ts.append(time.perf_counter() - t)
    one = len(o) / min(ts) / 1e6
    ctx = mp.get_context("fork")
    best = None
    for _ in range(frames):
        barrier = ctx.Barrier(2)
        out = ctx.Array("d", 2)
        half = len(o) // 2
        procs = [ctx.Process(target=_embree_worker, args=(tris, o[s], dirs[s], barrier, out, k))
                 for k, s in enumerate((slice(0, half), slice(half, None)))]
        for p in procs:
            p.start()
        for p in procs:
            p.join()
        wall = max(out[0], out[1])
        best = wall if best is None else min(best, wall)
    return one, len(o) / best / 1e6, ids


_COMPILE_SNIPPET = """
import sys, time
sys.path.insert(0, {root!r})
t0 = time.perf_counter()
from bench.trace import sphere, make_driver
from rchal.spec.registers import SIMX
d, dev, _ = make_driver(sphere(2000), lights=1)
d.options.ray_bounce = 2
t1 = time.perf_counter(); d.render(); t2 = time.perf_counter()
d.hal.write32(SIMX.addr("variant"), 1)
d.render(); t3 = time.perf_counter()
print(t1 - t0, t2 - t1, t3 - t2)
"""


def compile_times():
    """[(setup, f24 first frame, f64 first frame) cold, the same cached], in seconds."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    code = _COMPILE_SNIPPET.format(root=root)
    out = []
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for _ in range(2):
            r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                               timeout=1800)
            if r.returncode:
                raise RuntimeError(r.stderr)
            out.append(tuple(float(x) for x in r.stdout.strip().splitlines()[-1].split()))
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="skip the compile-time subprocesses")
    args = ap.parse_args(argv)
    import numba
    tris = sphere()
    d, dev, tree_name = make_driver(tris)
    rows = []
    t0 = time.perf_counter()
    d.render()
    f24, t24 = device_rate(d)
    hits_dev = (d.read_framebuffer().reshape(-1, 3).max(axis=1) > 0).mean()
    o, dirs = primary_rays(d)
    emb1, emb2, ids = embree_rates(tris, o, dirs, frames=5)
    from rchal.spec.registers import SIMX
    d.hal.write32(SIMX.addr("variant"), 1)
    f64, t64 = device_rate(d)
    d.hal.write32(SIMX.addr("variant"), 0)
    dl, dev_l, _ = make_driver(tris, lights=4)
    fl, tl = device_rate(dl)
    rep = dl.report()
    rows.append(("scene", f"{len(tris)} triangles, {W}x{H}, tree: {tree_name}"))
    rows.append(("hit fraction device / embree", f"{hits_dev:.4f} / {(ids >= 0).mean():.4f}"))
    rows.append(("device f24 primary", f"{f24:7.2f} Mrays/s  ({t24 * 1e3:.1f} ms/frame, "
                                       f"{numba.get_num_threads()} threads, "
                                       f"{numba.threading_layer()})"))
    rows.append(("device f64 primary", f"{f64:7.2f} Mrays/s  ({t64 * 1e3:.1f} ms/frame)"))
    rows.append(("embree 1 thread", f"{emb1:7.2f} Mrays/s"))
    rows.append(("embree 2 processes", f"{emb2:7.2f} Mrays/s"))
    rows.append(("ratio device f24 / embree 2", f"{f24 / emb2:7.2f}  (target >= 1.0, issue 16)"))
    rows.append(("ratio device f24 / embree 1", f"{f24 / emb1:7.2f}"))
    rays_l = sum(rep[f"ray_count_{k}"] for k in range(6))
    rows.append(("device f24, 4 shadowed lights", f"{W * H / tl / 1e6:7.2f} Mpixels/s, "
                                                  f"{rays_l / tl / 1e6:.2f} Mrays/s (incl. shadow rays)"))
    for name, scene in (("strips", strips), ("layers", layers)):
        other = scene()
        ds, _, _ = make_driver(other)
        rate, t = device_rate(ds)
        hits = (ds.read_framebuffer().reshape(-1, 3).max(axis=1) > 0).mean()
        so, sdirs = primary_rays(ds)
        _, e2, sids = embree_rates(other, so, sdirs, frames=3)
        rows.append((f"{name}: device f24 / embree 2", f"{rate / e2:7.2f}  ({rate:.2f} / {e2:.2f} Mrays/s, "
                                                       f"{t * 1e3:.1f} ms/frame, {len(other)} triangles, hit "
                                                       f"fraction {hits:.3f} / {(sids >= 0).mean():.3f}; "
                                                       f"target >= 0.8)"))
    if not args.quick:
        cold, warm = compile_times()
        for name, (setup, c24, c64) in (("cold cache", cold), ("cached", warm)):
            rows.append((f"first frame, {name}", f"f24 {c24:6.2f} s, f64 {c64:6.2f} s "
                                                 f"(import + setup before them {setup:.1f} s)"))
    rows.append(("load average (1, 5, 15 min)", " ".join(f"{x:.2f}" for x in os.getloadavg())
                 + f" on {os.cpu_count()} cpus"))
    width = max(len(r[0]) for r in rows)
    print(f"bench/trace.py  ({time.perf_counter() - t0:.0f} s)")
    for k, v in rows:
        print(f"  {k:<{width}}  {v}")


if __name__ == "__main__":
    main()

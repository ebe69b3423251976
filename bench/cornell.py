"""Shaded frames with shadows through the full stack against Mitsuba 3 and Embree, one run.

Scenes, each at 800x480 with 4 point lights and shadows (1 primary + 1 shadow ray per light
per pixel):
* the Cornell box of examples/guide_9_4_cornell_box.py, run by its own framework class: a
  frame is on_draw (the short block moves), rcFinish and rcReadPixels, so the dynamic
  blocks' tree build, encode and upload are in it;
* the 4-light sphere of bench/trace.py (about 100k triangles, driver level as there): a
  frame is Driver.render (upload, render, readback).
Peers on the same cores, same scene, same camera, lights at the same positions:
* Mitsuba 3, ``llvm_ad_rgb``, the ``direct`` integrator with ``emitter_samples`` = 4 and no
  BSDF samples, 1 sample per pixel, box filter: one camera ray and four shadow rays per
  pixel, as the device casts. Point lights fall off with 1/r^2 in Mitsuba (not on the
  device), so the shading differs; the work does not. For the Cornell box Mitsuba moves the
  short block every frame too (``params.update()``, which rebuilds its BVH). Its LLVM
  backend needs libLLVM: DRJIT_LIBLLVM_PATH, or the newest /usr/lib/*/libLLVM*.so found.
* Embree (embreex, rtcIntersect / rtcOccluded per ray, one thread: embreex holds the GIL)
  tracing the device's own primary rays (from its registers, as bench/trace.py) and from
  every primary hit one occlusion ray to each light; the time is the tracing only.
A peer that is not installed is reported as missing and left out of the ratios.
For the Cornell box a second rcsdk row is the same frame with rcDisable(RC_USE_SHADOW): the
device's frame without the shadow rays (4 of every 5 rays), the part of the frame that the
shadow rays do not explain.

    NUMBA_CACHE_DIR=.numba_cache .venv/bin/python -m bench.cornell [--frames 10]

Ratios are peer time / rcsdk time (above 1: rcsdk is faster). Each figure is the best frame
of the run (the machine is shared: the load average is printed with the table).
"""
from __future__ import annotations

import argparse
import glob
import math
import os
import tempfile
import time

import numpy as np

from bench.trace import W, H, make_driver, primary_rays, sphere

SHORT_BLOCK_NAME = "short_block"


def find_libllvm() -> str | None:
    """DRJIT_LIBLLVM_PATH if set, else the newest libLLVM shared library of the system."""
    if os.environ.get("DRJIT_LIBLLVM_PATH"):
        return os.environ["DRJIT_LIBLLVM_PATH"]
    found = sorted(glob.glob("/usr/lib/*/libLLVM*.so*") + glob.glob("/usr/lib/llvm-*/lib/libLLVM*.so*"))
    return found[-1] if found else None


def load_mitsuba():
    """The mitsuba module set to llvm_ad_rgb, or a string saying why it is missing."""
    lib = find_libllvm()
    if lib is None:
        return "no libLLVM found (apt-get install libllvm15, or set DRJIT_LIBLLVM_PATH)"
    os.environ["DRJIT_LIBLLVM_PATH"] = lib
    try:
        import mitsuba as mi
    except ImportError:
        return "mitsuba not installed (pip install 'rcsdk[bench]')"
    try:
        mi.set_variant("llvm_ad_rgb")
    except Exception as e:  # a variant that does not load names its reason
        return f"mitsuba variant llvm_ad_rgb unavailable: {e}"
    return mi


def _write_obj(path: str, tris: np.ndarray) -> None:
    v = np.asarray(tris, dtype=np.float64).reshape(-1, 3)
    f = np.arange(1, len(v) + 1).reshape(-1, 3)
    with open(path, "w") as fh:
        fh.write("".join(f"v {a:.7g} {b:.7g} {c:.7g}\n" for a, b, c in v))
        fh.write("".join(f"f {a} {b} {c}\n" for a, b, c in f))


def mitsuba_scene(mi, folder: str, meshes: dict[str, tuple[np.ndarray, tuple]], camera: dict,
                  lights: list[tuple], intensity: float):
    """A Mitsuba scene: meshes name -> ((N, 3, 3) triangles, rgb), a perspective camera
    (eye, target, up, fov, fov_axis), point lights at ``lights``."""
    scene = {"type": "scene",
             "integrator": {"type": "direct", "emitter_samples": len(lights), "bsdf_samples": 0},
             "sensor": {"type": "perspective", "fov": camera["fov"], "fov_axis": camera["fov_axis"],
                        "near_clip": 0.1, "far_clip": 1000.0,
                        "to_world": mi.ScalarTransform4f().look_at(origin=camera["eye"],
                                                                   target=camera["target"],
                                                                   up=camera["up"]),
                        "film": {"type": "hdrfilm", "width": W, "height": H,
                                 "rfilter": {"type": "box"}},
                        "sampler": {"type": "independent", "sample_count": 1}}}
    for name, (tris, rgb) in meshes.items():
        path = os.path.join(folder, f"{name}.obj")
        _write_obj(path, tris)
        scene[name] = {"type": "obj", "filename": path, "face_normals": True,
                       "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": list(rgb)}}}
    for i, p in enumerate(lights):
        scene[f"light{i}"] = {"type": "point", "position": list(p[:3]),
                              "intensity": {"type": "rgb", "value": [intensity] * 3}}
    return mi.load_dict(scene)


def mitsuba_frames(mi, scene, frames: int, move=None) -> tuple[float, np.ndarray]:
    """Best seconds per frame of ``frames`` renders (after a warm-up that compiles the kernel)
    and the last image; ``move(params, k)`` changes the scene before frame k."""
    params = mi.traverse(scene)
    best, img = math.inf, None
    for k in range(frames + 1):
        t = time.perf_counter()
        if move is not None:
            move(params, k)
        img = np.array(mi.render(scene, spp=1, seed=0))
        if k:
            best = min(best, time.perf_counter() - t)
    return best, img


def embree_time(tris: np.ndarray, o: np.ndarray, d: np.ndarray, lights: list[tuple],
                runs: int = 3) -> tuple[float, int] | str:
    """(best seconds, rays) of Embree tracing the primary rays and one occlusion ray from each
    hit to each light, or why it cannot."""
    try:
        from embreex import rtcore_scene as rtcs
        from embreex.mesh_construction import TriangleMesh
    except ImportError:
        return "embreex not installed (pip install 'rcsdk[bench]')"
    scene = rtcs.EmbreeScene()
    TriangleMesh(scene, np.ascontiguousarray(tris, dtype=np.float32))
    scene.run(o[:1000], d[:1000])
    best, rays = math.inf, 0
    for _ in range(runs):
        t0 = time.perf_counter()
        hit = scene.run(o, d, output=1)
        ttime = time.perf_counter() - t0
        ok = hit["geomID"] >= 0
        tf = hit["tfar"][ok].astype(np.float32)
        p = o[ok] + d[ok] * (tf * np.float32(0.9999))[:, None]
        shadow_o, shadow_d, dist = [], [], []
        for lp in lights:
            v = np.asarray(lp[:3], np.float32) - p
            n = np.linalg.norm(v, axis=1)
            shadow_o.append(p)
            shadow_d.append(v / n[:, None])
            dist.append(n * np.float32(0.9999))
        so, sd = np.concatenate(shadow_o), np.ascontiguousarray(np.concatenate(shadow_d))
        sdist = np.concatenate(dist).astype(np.float32)
        t1 = time.perf_counter()
        scene.run(np.ascontiguousarray(so), sd, dists=sdist, query="OCCLUDED")
        ttime += time.perf_counter() - t1
        best, rays = min(best, ttime), len(o) + len(so)
    return best, rays


def cornell_no_shadows(frames: int) -> float:
    """Best full-stack frame of the Cornell box with rcDisable(RC_USE_SHADOW): the same
    frame without its shadow rays (the device then casts only the primary rays), what
    the frame costs before the 4 of every 5 rays that the peers also cast."""
    from examples.guide_9_4_cornell_box import Tutorial
    from rcapi import RC_USE_SHADOW, rcDisable

    class NoShadows(Tutorial):
        def on_initialize(self) -> bool:
            ok = super().on_initialize()
            rcDisable(RC_USE_SHADOW)
            return ok

    run = NoShadows().run(frames=frames + 1, out_dir=None, keep_images=False)
    return min(f.total for f in run.frames[1:])


def cornell_rcsdk(frames: int) -> dict:
    """The guide's Cornell box through the full stack: best frame, and what the peers need
    (and the best frame without shadow rays, ``cornell_no_shadows``)."""
    from examples.guide_9_4_cornell_box import (CORNELL_GREEN, CORNELL_RED, CORNELL_WHITE,
                                                CORNELL_WHITE1, CORNELL_WHITE2, Light_Position1,
                                                Light_Position2, Light_Position3, Light_Position4,
                                                Tutorial)
    app = Tutorial()
    seen = {}

    def grab(f) -> None:
        if f.index == frames:
            ctx = app.context
            seen["tris"] = ctx.last_frame.triangles.vertices.copy()
            seen["rays"] = primary_rays(ctx.driver)
            seen["report"] = ctx.driver.report()
            seen["aniy"] = app.aniy

    run = app.run(frames=frames + 1, out_dir=None, keep_images=False, progress=grab)
    best = min(f.total for f in run.frames[1:])
    from examples import guide_9_4_cornell_box as g
    walls = {"left": (g.Left_Wall, CORNELL_RED), "right": (g.Right_Wall, CORNELL_GREEN),
             "floor": (g.Floor, CORNELL_WHITE), "ceiling": (g.Ceiling, CORNELL_WHITE),
             "back": (g.Back_Wall, CORNELL_WHITE), "tall": (g.Tall_Block, CORNELL_WHITE2),
             SHORT_BLOCK_NAME: (g.Short_Block, CORNELL_WHITE1)}
    meshes = {k: (np.asarray(v, np.float32).reshape(-1, 3, 3), tuple(c[:3])) for k, (v, c) in walls.items()}
    lights = [Light_Position1, Light_Position2, Light_Position3, Light_Position4]
    # rcFrustum(-1, 1, -0.6, 0.6, 1.7, ...): the horizontal field of view
    cam = dict(eye=[27.8, 27.3, -80.0], target=[27.8, 27.3, 0.0], up=[0, 1, 0],
               fov=math.degrees(2 * math.atan(1 / 1.7)), fov_axis="x")
    return dict(best=best, meshes=meshes, lights=lights, camera=cam, intensity=0.3 * 55.0 ** 2,
                no_shadows=cornell_no_shadows(frames), **seen)


def sphere_rcsdk(frames: int) -> dict:
    """bench/trace.py's 4-light sphere, driver level: best Driver.render wall time."""
    tris = sphere()
    d, _dev, _ = make_driver(tris, lights=4)
    d.render()
    best = math.inf
    for _ in range(frames):
        t = time.perf_counter()
        d.render()
        best = min(best, time.perf_counter() - t)
    lights = [tuple(li.position[:3]) for li in d.lights]
    cam = dict(eye=[0, 0, 2.6], target=[0, 0, 0], up=[0, 1, 0], fov=60.0, fov_axis="y")
    return dict(best=best, meshes={"sphere": (tris, (0.8, 0.8, 0.8))}, lights=lights, camera=cam,
                intensity=0.3 * 4.0 ** 2, tris=tris, rays=primary_rays(d), report=d.report())


def _move_short_block(mi, base: np.ndarray):
    key = f"{SHORT_BLOCK_NAME}.vertex_positions"

    def move(params, k: int) -> None:
        y = 10.0 - abs(10.0 - (0.1 * k) % 20.0)         # the guide's 0..10 bounce, 0.1 a frame
        v = base.copy()
        v[:, 1] += y
        params[key] = mi.Float(v.ravel())
        params.update()
    return move


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=10, help="timed frames per renderer (best shown)")
    ap.add_argument("--no-sphere", action="store_true", help="only the Cornell box")
    args = ap.parse_args(argv)
    mi = load_mitsuba()
    t_start = time.perf_counter()
    scenes = [("Cornell box (guide 9.4), full stack", cornell_rcsdk)]
    if not args.no_sphere:
        scenes.append(("4-light sphere (bench/trace.py), driver", sphere_rcsdk))
    notes, rows = [], []
    for title, fn in scenes:
        r = fn(args.frames)
        dev_rays = sum(r["report"][f"ray_count_{k}"] for k in range(6))
        row = {"scene": title, "tris": len(r["tris"]), "rc": r["best"], "rc_rays": dev_rays,
               "rc_no_shadows": r.get("no_shadows")}
        if isinstance(mi, str):
            row["mi"] = None
        else:
            with tempfile.TemporaryDirectory() as folder:
                sc = mitsuba_scene(mi, folder, r["meshes"], r["camera"], r["lights"], r["intensity"])
                move = None
                if SHORT_BLOCK_NAME in r["meshes"]:
                    key = f"{SHORT_BLOCK_NAME}.vertex_positions"
                    base = np.array(mi.traverse(sc)[key], dtype=np.float32).reshape(-1, 3)
                    move = _move_short_block(mi, base)
                row["mi"], _img = mitsuba_frames(mi, sc, args.frames, move)
        o, d = r["rays"]
        em = embree_time(r["tris"], o, d, r["lights"])
        if isinstance(em, str):
            row["em"] = None
            notes.append(f"Embree missing: {em}")
        else:
            row["em"], row["em_rays"] = em
        rows.append(row)
    if isinstance(mi, str):
        notes.append(f"Mitsuba missing: {mi}")
    print(f"bench/cornell.py  ({time.perf_counter() - t_start:.0f} s; {W}x{H}, 4 point lights with "
          f"shadows, best of {args.frames} frames; load average "
          + " ".join(f"{x:.2f}" for x in os.getloadavg()) + f" on {os.cpu_count()} cpus)")
    print(f"  {'scene':<42} {'renderer':<28} {'ms/frame':>9} {'frames/s':>9} {'Mitsuba/x':>10} "
          f"{'Embree/x':>9}")
    for row in rows:
        entries = [("rcsdk (device f24, inproc)", row["rc"]),
                   ("Mitsuba 3 llvm_ad_rgb direct", row["mi"]),
                   ("Embree 1 thread (rays only)", row["em"])]
        if row["rc_no_shadows"] is not None:
            entries.insert(1, ("rcsdk, no shadow rays", row["rc_no_shadows"]))
        for k, (name, t) in enumerate(entries):
            label = row["scene"] if k == 0 else ""
            if t is None:
                print(f"  {label:<42} {name:<28} {'missing':>9}")
                continue
            ratio_mi = f"{row['mi'] / t:10.2f}" if row["mi"] else f"{'-':>10}"
            ratio_em = f"{row['em'] / t:9.2f}" if row["em"] else f"{'-':>9}"
            print(f"  {label:<42} {name:<28} {t * 1e3:9.1f} {1 / t:9.2f} {ratio_mi} {ratio_em}")
        extra = f", Embree {row['em_rays']} rays" if row.get("em") else ""
        print(f"  {'':<42} {row['tris']} triangles; device {row['rc_rays']} rays (primary + "
              f"shadow){extra}")
    for n in notes:
        print(f"  {n}")


if __name__ == "__main__":
    main()

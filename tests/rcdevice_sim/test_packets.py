"""The primary-ray packets (units/packets) against closest_hit, ray by ray.

The expectation is the single-ray walk of units/traversal (itself tested against
Moller-Trumbore in test_units): for every pixel the same primitive, distance,
barycentrics and error bit for bit, and the same node-step and triangle-test counts for the
tile. The scenes come from the driver (its SAH tree), the frame's arrays from the device
(render_frame's arguments, captured). Cases: random triangle soups seen from random eyes in
every variant (f24, f64, f32 records, f24x arithmetic), an eye on a split plane (the lanes
disagree on the near child: the packets there trace their rays alone), a tiny watchdog
(every packet falls back and the rays report error 5), a static and a dynamic group (the top
level), partial tiles.
"""
from __future__ import annotations

import numpy as np
import pytest

import rcdevice_sim.device as device_module
from rcddk.driver import DeviceError, Driver
from rcddk.scene import TriangleSet
from rcdevice_sim import abi as A
from rcdevice_sim import pipeline as P
from rcdevice_sim.units import packets as K
from rcdevice_sim.units.raygen import primary_direction, reciprocal
from rcdevice_sim.abi import G_GROUPS, G_LEAF_F, G_LEAF_I, G_NODES_F, G_NODES_I
from rcdevice_sim.units.traversal import STACK, closest_hit

from .devsim_helpers import camera, device_hal

W, H = 40, 24  # 3 x 2 tiles, the last column and row partial


def soup(rng, n=800, spread=2.0, size=0.5):
    c = rng.uniform(-spread, spread, (n, 1, 3))
    return (c + rng.uniform(-size, size, (n, 3, 3))).astype(np.float32)


def frame_arrays(monkeypatch, tris, eye, precision="f24", dynamic=None, watchdog=0,
                 centre=(0, 0, 0)):
    """render_frame's arguments of one frame of ``tris`` seen from ``eye``."""
    captured = {}
    real = device_module.render_frame

    def grab(*args, **kw):
        captured["args"] = args
        return real(*args, **kw)

    monkeypatch.setattr(device_module, "render_frame", grab)
    dev, hal = device_hal(precision=precision)
    if watchdog:
        from rchal.spec.registers import SIMX
        hal.write32(SIMX.addr("watchdog"), watchdog)
    d = Driver(hal, W, H)
    d.camera = camera(eye, centre, W, H, fov_y=70.0)
    d.options.shadow = False
    d.set_static(TriangleSet(tris))
    try:
        d.render(dynamic=dynamic)
    except DeviceError:  # the watchdog case: the frame reports error 5
        assert watchdog
    return captured["args"]


def run_both(args):
    """(packet results, their counters, fallbacks), (closest_hit results, its counters)."""
    cam, fp, ip, geo, _shade, _fb, _tc, fx, _tex = args
    ft = cam.dtype
    top = ip[A.IP_UNITS] & 1
    tmin, tmax, watchdog, bary = fp[A.FP_TMIN], ft.type(P.T_MAX), ip[A.IP_WATCHDOG], fp[A.FP_BARY_ERR]
    scene = (geo[G_GROUPS], geo[G_NODES_F], geo[G_NODES_I], geo[G_LEAF_F], geo[G_LEAF_I])
    stk = (np.empty(STACK + 1, np.int64), np.empty(STACK + 1, ft), np.empty(STACK + 1, ft))
    ray = np.zeros((A.N_V, 3), ft)
    pk_res = {}
    ref_res = {}
    pk_cnt = np.zeros(A.N_COUNTERS, np.int64)
    ref_cnt = np.zeros(A.N_COUNTERS, np.int64)
    alone = 0
    for ty in range((H + K.TILE - 1) // K.TILE):
        for tx in range((W + K.TILE - 1) // K.TILE):
            pf = np.zeros(K.PF_ROWS * K.LANES, ft)
            sk_n = np.zeros(K.PACKET_STACK, np.int64)
            sk_f = np.zeros((K.PACKET_STACK, K.SK_ROWS * K.LANES), ft)
            res_f = np.full((K.TILE * K.TILE, 6), np.nan, ft)
            res_i = np.full((K.TILE * K.TILE, 2), -7, np.int64)
            alone += K.primary_hits(tx, ty, W, H, cam, tmin, tmax, *scene, watchdog, pf, sk_n, sk_f,
                                    ray, *stk, res_f, res_i, pk_cnt, fx, top, bary)
            for yy in range(K.TILE):
                for xx in range(K.TILE):
                    x, y = tx * K.TILE + xx, ty * K.TILE + yy
                    if x >= W or y >= H:
                        continue
                    k = yy * K.TILE + xx
                    pk_res[x, y] = (int(res_i[k, 0]), int(res_i[k, 1]), *res_f[k, :3].tolist())
                    r = np.zeros((3, 3), ft)
                    r[0] = cam[:3]
                    primary_direction(cam, x, y, r[1], fx)
                    reciprocal(r[1], r[2], fx)
                    assert np.array_equal(res_f[k, 3:], r[1])
                    p, t, b, g, e = closest_hit(r, tmin, tmax, np.int64(-1), *scene, watchdog, *stk,
                                                ref_cnt, fx, top, bary)
                    ref_res[x, y] = (int(p), int(e), float(t), float(b), float(g))
    return pk_res, pk_cnt, alone, ref_res, ref_cnt


def assert_same(pk_res, pk_cnt, ref_res, ref_cnt):
    bad = [(xy, pk_res[xy], ref_res[xy]) for xy in ref_res if pk_res[xy] != ref_res[xy]]
    assert not bad, f"{len(bad)} of {len(ref_res)} pixels differ, e.g. {bad[:3]}"
    assert pk_cnt[A.C_NODES] == ref_cnt[A.C_NODES] and pk_cnt[A.C_TRIS] == ref_cnt[A.C_TRIS]


@pytest.mark.parametrize("precision,seed", [("f24", s) for s in range(4)] + [("f64", s) for s in range(4)]
                         + [("f32", 0), ("f32", 1), ("f24x", 0), ("f24x", 1)])
def test_packets_find_the_hits_of_the_single_ray_walk(monkeypatch, precision, seed):
    rng = np.random.default_rng(seed)
    eye = rng.uniform(-1, 1, 3) + np.array([0.0, 0.0, 4.0])
    pk_res, pk_cnt, alone, ref_res, ref_cnt = run_both(frame_arrays(monkeypatch, soup(rng), eye, precision))
    hits = sum(r[0] >= 0 for r in ref_res.values())
    assert hits > len(ref_res) // 4, "the scene must cover the view"
    assert_same(pk_res, pk_cnt, ref_res, ref_cnt)
    assert pk_cnt[A.C_NODES] > 0


def test_an_eye_on_a_split_plane_falls_back_and_finds_the_same_hits(monkeypatch):
    rng = np.random.default_rng(7)
    tris = soup(rng)
    geo = frame_arrays(monkeypatch, tris, (0.3, 0.2, 4.0))[3]
    meta = geo[G_NODES_I][1::2].astype(np.int64)
    # the shallowest split on x or y (pre-order: the root's first); the rays of an eye on
    # that plane point to both sides of it, and the view is turned so that the plane's
    # image is a column (a row) inside a packet, not on a packet border
    node = next(n for n in range(meta.size) if meta[n] & 7 in (0, 1))
    axis = int(meta[node] & 7)
    split = float(geo[G_NODES_F][2 * node])
    eye = [0.3, 0.2, 4.0]
    eye[axis] = split
    centre = [0.0, 0.0, 0.0]
    centre[axis] = split + (2.2 if axis == 0 else 1.3)
    args = frame_arrays(monkeypatch, tris, eye, centre=centre)
    pk_res, pk_cnt, alone, ref_res, ref_cnt = run_both(args)
    assert alone > 0, f"some packet must straddle the plane (node {node}, axis {axis}, {split})"
    assert_same(pk_res, pk_cnt, ref_res, ref_cnt)


def test_a_tiny_watchdog_makes_every_ray_report_its_own_error(monkeypatch):
    rng = np.random.default_rng(3)
    pk_res, pk_cnt, alone, ref_res, ref_cnt = run_both(
        frame_arrays(monkeypatch, soup(rng), (0.2, 0.1, 4.0), watchdog=6))
    assert sum(r[1] == 5 for r in ref_res.values()) > 0
    assert alone > 0
    assert_same(pk_res, pk_cnt, ref_res, ref_cnt)


def test_static_and_dynamic_groups(monkeypatch):
    rng = np.random.default_rng(11)
    dyn = TriangleSet(soup(rng, n=60, spread=1.0, size=0.3) + np.float32([0.5, 0.0, 1.0]))
    args = frame_arrays(monkeypatch, soup(rng), (0.1, 0.4, 4.0), dynamic=dyn)
    assert args[2][A.IP_UNITS] & 1 and args[3][G_GROUPS].shape[0] >= 2, "a top level with two groups"
    pk_res, pk_cnt, alone, ref_res, ref_cnt = run_both(args)
    assert_same(pk_res, pk_cnt, ref_res, ref_cnt)

"""Unit tests of the device's ray units against independent expectations.

Each test calls a numba unit function directly (from Python) and compares it with a
formula written here from the spec (ALGORITHMS.md 4, 5, 6), not with the unit's own code.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from rcddk.encode import camera_option_values, pixel_geometry, wald_coefficients
from rcdevice_sim.units.raygen import primary_direction
from rcdevice_sim.units.secondary import offset_origin, reflect, refract
from rcdevice_sim.abi import (L_ATT_END, L_ATT_ON, L_ATT_START, L_ATT_W, L_COS_IN, L_COS_OUT,
                              L_DIR, L_FALLOFF, L_TYPE, LEAF_AXIS, LEAF_COLS, LIGHT_COLS, TYPE_SPOT)
from rcdevice_sim.units.shading import distance_attenuation, spot_factor
from rcdevice_sim.units.traversal import leaf_test, wald_test

from .devsim_helpers import camera

RNG = np.random.default_rng(1234)


# -- ray generation (4.1) -------------------------------------------------------------
def _cam_array(cam, w, h, dtype=np.float64):
    v = camera_option_values(cam)
    g = pixel_geometry(cam, w, h)
    keys = ["eye_x", "eye_y", "eye_z"] + [f"basis{i}_{c}" for i in range(3) for c in "xyz"] + ["distance"]
    return np.array([v[k] for k in keys] + [g["pixel_size_x"], g["pixel_size_y"], g["start_x"],
                                            g["start_y"]], dtype=dtype)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_primary_ray_is_the_pinhole_ray_through_the_pixel_centre(dtype):
    w, h = 64, 40
    cam = camera((1.0, 2.0, 3.0), (-0.5, 0.25, -1.0), w, h, fov_y=50.0, near=0.3)
    arr = _cam_array(cam, w, h, dtype)
    eye = np.array(cam.eye)
    fwd = np.array(cam.center) - eye
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, cam.up)
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    out = np.empty(3, dtype=dtype)
    for x, y in [(0, 0), (63, 39), (31, 20), (10, 33)]:
        # the point of the image plane at distance near that the pixel centre covers
        px = (-0.5 + (x + 0.5) / w) * cam.view_width
        py = (0.5 - (y + 0.5) / h) * cam.view_height
        want = fwd * cam.near + right * px + up * py
        want /= np.linalg.norm(want)
        primary_direction(arr, x, y, out)
        tol = 1e-5 if dtype == np.float32 else 1e-12
        np.testing.assert_allclose(out, want, atol=tol)


# -- Wald test (5.8) vs Moller-Trumbore -----------------------------------------------
def _moller_trumbore(o, d, v0, v1, v2):
    e1, e2 = v1 - v0, v2 - v0
    p = np.cross(d, e2)
    det = e1 @ p
    if abs(det) < 1e-14:
        return None
    s = o - v0
    u = (s @ p) / det
    q = np.cross(s, e1)
    v = (d @ q) / det
    t = (e2 @ q) / det
    return t, u, v


EDGE_MARGIN = 1e-3
"""Barycentric distance from an edge within which the two tests may disagree (the Wald test
accepts up to 2^-14 outside, ALGORITHMS 5.7)."""


def test_wald_agrees_with_moller_trumbore_away_from_edges():
    n = 3000
    tris = RNG.normal(size=(n, 3, 3))
    coef, axis = wald_coefficients(tris)
    rec = np.concatenate([coef, axis[:, None].astype(np.float64)], axis=1)
    agree = compared = 0
    for i in range(n):
        o = RNG.normal(size=3) * 3
        target = tris[i].mean(axis=0) + RNG.normal(size=3) * 0.7
        d = target - o
        d /= np.linalg.norm(d)
        mt = _moller_trumbore(o, d, *tris[i])
        t, b, g, ok = wald_test(rec, i, o, d, 0.0, 1e30)
        if mt is None:
            continue
        tm, um, vm = mt
        inside = um >= 0 and vm >= 0 and um + vm <= 1 and tm >= 0
        margin = min(abs(um), abs(vm), abs(1 - um - vm))
        if margin < EDGE_MARGIN:
            continue
        compared += 1
        assert ok == inside, (i, mt, (t, b, g))
        if inside:
            agree += 1
            # the records hold 1/n_k rounded to float32 (ALGORITHMS 3): 1e-6 relative
            assert t == pytest.approx(tm, rel=1e-6, abs=1e-6)
            assert b == pytest.approx(um, abs=1e-5)   # beta weights vertex 1
            assert g == pytest.approx(vm, abs=1e-5)   # gamma weights vertex 2
    assert compared > 2500 and agree > 300


def test_wald_rejects_distances_outside_the_interval():
    tri = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]]], dtype=np.float64)
    coef, axis = wald_coefficients(tri)
    rec = np.concatenate([coef, axis[:, None].astype(np.float64)], axis=1)
    o = np.array([0.2, 0.2, 1.0])
    d = np.array([0.0, 0.0, -1.0])
    assert wald_test(rec, 0, o, d, 0.0, 10.0)[3]
    assert not wald_test(rec, 0, o, d, 0.0, 0.5)[3]
    assert not wald_test(rec, 0, o, -d, 0.0, 10.0)[3]  # behind the origin: t = -1



@pytest.mark.parametrize("dtype, itype", [(np.float32, np.int32), (np.float64, np.int64)])
def test_leaf_test_is_wald_test_on_the_leaf_order_record(dtype, itype):
    """The shadow walk's test on a leaf-order record (abi.G_LEAF_F) gives wald_test's fixed-
    tolerance answer bit for bit (an equality check, not an independent expectation): rays
    near the edges, so that both sides of every decision occur."""
    n = 2000
    tris = RNG.normal(size=(n, 3, 3))
    coef, axis = wald_coefficients(tris)
    rec = np.concatenate([coef, axis[:, None]], axis=1).astype(dtype)
    leaf_f = np.zeros((n, LEAF_COLS), dtype=dtype)
    leaf_f[:, :coef.shape[1]] = coef
    leaf_i = leaf_f.view(itype)
    leaf_i[:, LEAF_AXIS] = axis
    accepted = 0
    for i in range(n):
        o = (RNG.normal(size=3) * 3).astype(dtype)
        w = RNG.dirichlet((1, 1, 1)) * 1.02 - 0.0066
        d = (w @ tris[i] - o).astype(dtype)
        d /= np.linalg.norm(d)
        tlo, thi = dtype(0.5), dtype(RNG.uniform(1.0, 8.0))
        want = wald_test(rec, i, o, d, tlo, thi, None, 0.0)
        got = leaf_test(leaf_f, leaf_i, np.uint64(i), o, d, tlo, thi, None)
        assert got[3] == want[3], i
        if want[3]:
            accepted += 1
            assert [np.asarray(x).tobytes() for x in got[:3]] == [np.asarray(x).tobytes() for x in want[:3]], i
    assert 300 < accepted < n - 300


# -- secondary rays (6.6) ---------------------------------------------------------------
def _unit(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def test_reflection_is_the_mirror_direction():
    for _ in range(200):
        n = _unit(RNG.normal(size=3))
        d = _unit(RNG.normal(size=3))
        if d @ n > 0:
            d = -d
        out = np.empty(3)
        reflect(d, n, out)
        # angle of incidence = angle of reflection, in the plane of d and n
        assert out @ n == pytest.approx(-(d @ n), abs=1e-12)
        np.testing.assert_allclose(out - (out @ n) * n, d - (d @ n) * n, atol=1e-12)


@pytest.mark.parametrize("eta1, eta2", [(1.0, 1.5), (1.5, 1.0), (1.0, 1.33), (1.2, 1.2)])
def test_refraction_obeys_snell(eta1, eta2):
    a = eta1 / eta2
    for _ in range(200):
        n = _unit(RNG.normal(size=3))
        d = _unit(RNG.normal(size=3))
        if d @ n > 0:
            d = -d
        sin_i = np.linalg.norm(np.cross(d, n))
        out = np.empty(3)
        ok = refract(d, n, a, out)
        if a * sin_i >= 1.0 - 1e-12:
            assert not ok
            continue
        assert ok
        assert np.linalg.norm(out) == pytest.approx(1.0, abs=1e-12)
        assert np.linalg.norm(np.cross(out, n)) == pytest.approx(a * sin_i, abs=1e-12)
        assert out @ n < 0  # continues through the surface
        # in the plane of incidence: out, d and n are coplanar
        assert abs(np.linalg.det(np.stack([out, d, n]))) < 1e-12


def test_total_internal_reflection_at_the_critical_angle():
    a = 1.5  # leaving glass (eta 1.5) into air: the device's ratio is inverted to 1.5
    crit = math.asin(1 / a)
    n = np.array([0.0, 0.0, 1.0])
    out = np.empty(3)
    for ang, expect in ((crit - 1e-6, True), (crit + 1e-6, False), (crit + 0.2, False), (0.3, True)):
        d = np.array([math.sin(ang), 0.0, -math.cos(ang)])
        assert refract(d, n, a, out) == expect, ang


def test_origin_offsets_move_against_and_along_the_ray():
    p = np.array([2.0, -4.0, 0.0])
    d = np.array([0.5, 0.5, -0.7])
    against = np.empty(3)
    along = np.empty(3)
    offset_origin(p, d, -1.0, against)
    offset_origin(p, d, 1.0, along)
    assert against[0] < 2.0 and against[1] < -4.0 and against[2] == 0.0
    assert along[0] > 2.0 and along[1] > -4.0
    assert np.all(np.abs(against - p) <= 8 * 2.0 ** -16 * np.abs(p))


# -- light factors (6.3) ------------------------------------------------------------------
def _spot(cos_in, cos_out, falloff):
    light = np.zeros(LIGHT_COLS)
    light[L_DIR:L_DIR + 3] = (0, 0, -1)  # shining down -z
    light[L_COS_IN], light[L_COS_OUT], light[L_FALLOFF] = cos_in, cos_out, falloff
    light[L_TYPE] = TYPE_SPOT
    return light


def test_spot_factor_curve():
    ci, co, e = math.cos(math.radians(10)), math.cos(math.radians(30)), 2.0
    light = _spot(ci, co, e)
    for deg in np.linspace(0, 60, 121):
        lhat = np.array([math.sin(math.radians(deg)), 0.0, math.cos(math.radians(deg))])  # towards the light
        f, inside = spot_factor(light, lhat)
        c = math.cos(math.radians(deg))
        if c < co:
            assert f == 0 and not inside
        elif c > ci:
            assert f == 1 and inside
        else:
            assert inside
            assert f == pytest.approx(((c - co) / (ci - co)) ** e, rel=1e-12)


def test_distance_attenuation_curve():
    light = np.zeros(LIGHT_COLS)
    light[L_ATT_ON] = 1
    light[L_ATT_START], light[L_ATT_END] = 1.0, 10.0
    light[L_ATT_W:L_ATT_W + 3] = (0.5, 0.25, 0.125)
    for dist in np.linspace(0, 12, 97):
        got = distance_attenuation(light, dist)
        if dist <= 1.0:
            want = 1.0
        elif dist > 10.0:
            want = 0.0
        else:
            want = 1.0 / (0.5 + 0.25 * dist + 0.125 * dist * dist)
        assert got == pytest.approx(want, rel=1e-12)
    light[L_ATT_ON] = 0
    assert distance_attenuation(light, 100.0) == 1.0

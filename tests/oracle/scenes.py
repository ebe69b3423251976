"""Random array scenes drawn through rcapi and described for the GLES 1.1 oracle (gles1.py).

One generator for the oracle tests that compare Mesa with rcapi: test_api.py (the triangles
the API hands the driver) and test_device_coverage.py (the device's own image). Each random
draw is a loose blob of 4..9 points (4 or 8 for quads) in client arrays of one vertex type
(BYTE, SHORT, FIXED, FLOAT), size 2..4 (4: homogeneous, the same point after the divide),
tightly packed or strided with junk around, behind random transforms and a push / pop; the
oracle gets the same bytes, quads split in two triangles (ES has no quads) and the index
types ES 1.1 lacks (int) narrowed to unsigned shorts. ``SCENES`` lists one scene per mode,
vertex type and index type (drawn with ``draw_scene``, 2..4 draws each).
"""
from __future__ import annotations

import numpy as np
import pytest

from rcapi import (RC_BYTE, RC_FIXED, RC_FLOAT, RC_INT, RC_MODELVIEW, RC_QUADS, RC_SHORT,
                   RC_TRIANGLE_FAN, RC_TRIANGLE_STRIP, RC_TRIANGLES, RC_UNSIGNED_BYTE,
                   RC_UNSIGNED_INT, RC_UNSIGNED_SHORT, RC_VERTEX_ARRAY, rcDrawArrays,
                   rcDrawElements, rcEnableClientState, rcLoadIdentity, rcLoadMatrixf,
                   rcMatrixMode, rcMultMatrixf, rcPopMatrix, rcPushMatrix, rcRotatef, rcScalef,
                   rcTranslatef, rcuLookAt, rcuPerspective, rcVertexPointer, rcViewport)

from . import gles1 as g

from .gles1 import (GL_TRIANGLE_FAN, GL_TRIANGLE_STRIP, GL_TRIANGLES, GL_UNSIGNED_BYTE,
                    GL_UNSIGNED_SHORT)

CAMERA = dict(eye=(0.0, 0.5, 0.0), center=(0.0, 0.0, -6.0), up=(0.0, 1.0, 0.0), fovy=50.0,
              near=0.5, far=100.0)
"""The scenes' camera, in the oracle's terms (gluLookAt + gluPerspective)."""
_oracles: dict = {}


def oracle(width: int, height: int) -> g.Gles1Oracle:
    """The shared Mesa context of this size (made on first use); if it cannot start, the
    test fails with the reason (never skips)."""
    o = _oracles.get((width, height))
    if o is None:
        try:
            o = g.Gles1Oracle(width, height)
        except g.OracleUnavailable as exc:
            o = exc
        _oracles[width, height] = o
    if isinstance(o, g.OracleUnavailable):
        pytest.fail(f"GLES 1.1 oracle unavailable: {o.reason}", pytrace=False)
    return o


def close_oracles() -> None:
    """Close every shared context (a module's teardown; the next use opens a new one)."""
    for o in _oracles.values():
        if isinstance(o, g.Gles1Oracle):
            o.close()
    _oracles.clear()


def f32(rng, lo, hi, n=None):
    """Uniform random numbers rounded to float32 (what GL and rcapi take), as float64."""
    if n:
        return np.float32(rng.uniform(lo, hi, n)).astype(np.float64)
    return float(np.float32(rng.uniform(lo, hi)))


def random_ops(rng, n_ops: int, with_stack=True):
    """A random list of matrix operations in gles1.py's op format (push / pop balanced)."""
    ops, depth = [], 1
    for _ in range(n_ops):
        k = rng.integers(0, 7 if with_stack else 5)
        if k == 0:
            ops.append(("translate", *f32(rng, -3, 3, 3)))
        elif k == 1:
            axis = f32(rng, -1, 1, 3)
            if np.linalg.norm(axis) < 0.1:
                axis = np.array([0.0, 0.0, 1.0])
            ops.append(("rotate", f32(rng, -180, 180), *axis))
        elif k == 2:
            ops.append(("scale", *(f32(rng, 0.5, 2, 3) * rng.choice([-1, 1], 3))))
        elif k == 3:
            m = np.eye(4)
            m[:3, :3] += f32(rng, -0.3, 0.3, 9).reshape(3, 3)
            m[:3, 3] = f32(rng, -2, 2, 3)
            ops.append(("load" if rng.random() < 0.3 else "mult", g.pack_matrix(m)))
        elif k == 4:
            ops.append(("load_identity",) if rng.random() < 0.2 else ("translate", 0.0, 0.0, 0.0))
        elif k == 5 and depth < 32:
            ops.append(("push",))
            depth += 1
        elif k == 6 and depth > 1:
            ops.append(("pop",))
            depth -= 1
    return ops


def apply_ops(ops) -> None:
    """The same operations through rcapi, on the current matrix mode."""
    for op in ops:
        name, a = op[0], op[1:]
        if name == "translate":
            rcTranslatef(*a)
        elif name == "rotate":
            rcRotatef(*a)
        elif name == "scale":
            rcScalef(*a)
        elif name == "load":
            rcLoadMatrixf(np.float32(a[0]))
        elif name == "mult":
            rcMultMatrixf(np.float32(a[0]))
        elif name == "load_identity":
            rcLoadIdentity()
        elif name == "push":
            rcPushMatrix()
        elif name == "pop":
            rcPopMatrix()


TYPES = {RC_FLOAT: ("<f4", 1.0), RC_FIXED: ("<i4", 65536.0), RC_SHORT: ("<i2", 100.0),
         RC_BYTE: ("i1", 25.0)}
INDEX = {RC_UNSIGNED_BYTE: ("u1", GL_UNSIGNED_BYTE), RC_BYTE: ("u1", GL_UNSIGNED_BYTE),
         RC_UNSIGNED_SHORT: ("<u2", GL_UNSIGNED_SHORT), RC_SHORT: ("<u2", GL_UNSIGNED_SHORT),
         RC_UNSIGNED_INT: ("<u4", GL_UNSIGNED_SHORT), RC_INT: ("<u4", GL_UNSIGNED_SHORT)}


def random_draw(rng, mode: int, vtype: int, index_type: int | None):
    """(our draw description, the oracle's draw dict)."""
    dtype, scale = TYPES[vtype]
    size = int(rng.integers(2, 5)) if vtype == RC_FLOAT else int(rng.choice([2, 3]))
    n = int(rng.integers(4, 10)) if mode != RC_QUADS else 4 * int(rng.integers(1, 3))
    # object-space points: a loose blob so that strips and fans stay large
    centre = rng.uniform(-1, 1, 2)
    ang = np.sort(rng.uniform(0, 2 * np.pi, n)) if mode in (RC_TRIANGLE_FAN, RC_QUADS) else \
        rng.uniform(0, 2 * np.pi, n)
    rad = rng.uniform(0.6, 1.4, n)
    pts = np.stack([centre[0] + rad * np.cos(ang), centre[1] + rad * np.sin(ang),
                    rng.uniform(-0.5, 0.5, n), rng.uniform(0.7, 1.5, n)], axis=1)
    if size < 4:
        pts[:, 3] = 1.0
    if size == 2:
        pts[:, 2] = 0.0
    vals = pts[:, :size].copy()
    if size == 4:
        vals[:, :3] *= vals[:, 3:4]       # homogeneous: the same point after the divide
    raw_vals = np.round(vals * scale) if vtype != RC_FLOAT else vals
    item = np.dtype(dtype).itemsize
    lead = int(rng.integers(0, 3)) * 4                        # interleaved: data before
    stride = 0 if rng.random() < 0.3 else size * item + int(rng.integers(0, 4)) * 4
    step = stride or size * item
    buf = np.frombuffer(rng.bytes(lead + step * n + 8), np.uint8).copy()   # junk around
    for i in range(n):
        o = lead + i * step
        buf[o:o + size * item] = np.frombuffer(raw_vals[i].astype(dtype).tobytes(), np.uint8)
    vbytes = buf[lead:]
    ops = [("translate", 0.0, 0.0, -6.0), ("rotate", float(rng.uniform(-40, 40)), 0.0, 1.0, 0.0),
           ("rotate", float(np.float32(rng.uniform(-180, 180))), 0.0, 0.0, 1.0),
           ("scale", *(f32(rng, 2.0, 3.0, 3) / (1.0 if vtype == RC_FIXED else scale))), ("push",),
           ("translate", *f32(rng, -0.3, 0.3, 3)), ("pop",)]
    gl_mode = {RC_TRIANGLES: GL_TRIANGLES, RC_TRIANGLE_STRIP: GL_TRIANGLE_STRIP,
               RC_TRIANGLE_FAN: GL_TRIANGLE_FAN, RC_QUADS: GL_TRIANGLES}[mode]
    ours = dict(mode=mode, vtype=vtype, size=size, stride=stride, vbytes=vbytes, ops=ops)
    theirs = dict(mode=gl_mode, vertices=vbytes.tobytes(), size=size, type=vtype, stride=stride,
                  modelview=ops)
    if index_type is not None or mode == RC_QUADS:
        order = rng.permutation(n) if mode == RC_TRIANGLES else np.arange(n)
        ours_idx = order
        if mode == RC_QUADS:
            q = ours_idx.reshape(-1, 4)
            gl_idx = np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]], axis=1).ravel()
        else:
            gl_idx = ours_idx
        it = index_type if index_type is not None else RC_UNSIGNED_SHORT
        ours.update(indices=ours_idx.astype(INDEX[it][0]).tobytes(), index_type=it, count=n)
        theirs.update(indices=gl_idx.astype("<u2" if INDEX[it][1] == GL_UNSIGNED_SHORT else "u1").tobytes(),
                      index_type=INDEX[it][1], count=len(gl_idx))
    else:
        ours["count"] = theirs["count"] = n
    return ours, theirs


def draw_ours(d) -> None:
    rcMatrixMode(RC_MODELVIEW)
    rcLoadIdentity()
    apply_ops(d["ops"])
    rcEnableClientState(RC_VERTEX_ARRAY)
    rcVertexPointer(d["size"], d["vtype"], d["stride"], d["vbytes"])
    if "indices" in d:
        rcDrawElements(d["mode"], d["count"], d["index_type"], d["indices"])
    else:
        rcDrawArrays(d["mode"], 0, d["count"])


SCENES = [(seed, mode, vtype, it) for seed, (mode, vtype, it) in enumerate(
    (m, t, i) for m in (RC_TRIANGLES, RC_TRIANGLE_STRIP, RC_TRIANGLE_FAN, RC_QUADS)
    for t in TYPES for i in (None, RC_UNSIGNED_BYTE, RC_SHORT, RC_UNSIGNED_INT)
    if not (m == RC_QUADS and i is None))]


def random_scene(seed: int, mode: int, vtype: int, index_type: int | None) -> list:
    """The draws of scene ``seed``: a list of (ours, theirs) pairs as ``random_draw`` makes."""
    rng = np.random.default_rng(1000 + seed)
    return [random_draw(rng, mode, vtype, index_type) for _ in range(int(rng.integers(2, 5)))]


def draw_scene(draws: list, width: int, height: int, camera: dict = CAMERA) -> None:
    """The viewport, the camera and ``draws`` through rcapi on the current context."""
    rcViewport(0, 0, width, height)
    rcuPerspective(camera["fovy"], width / height, camera["near"], camera["far"])
    rcuLookAt(*camera["eye"], *camera["center"], *camera["up"])
    for ours, _ in draws:
        draw_ours(ours)

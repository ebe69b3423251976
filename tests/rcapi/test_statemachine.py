"""Random call sequences (valid and invalid) against a small model: every call's error code
is the one the model expects, and a call that raises an error changes no state."""
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, settings, strategies as st
from hypothesis.stateful import RuleBasedStateMachine, invariant, rule

import rcapi
from rcapi import *  # noqa: F401,F403
from rcapi import Context
from .rcapi_state import snapshot

MODES = [RC_MODELVIEW, RC_PROJECTION, RC_TEXTURE]
CAPS = [RC_LIGHTING, RC_LIGHT0, RC_LIGHT3, RC_TEXTURE_2D, RC_USE_SHADOW, RC_USE_TEXTURE_ONLY,
        RC_MATRIX_PALETTE_OES, RC_FOG, RC_BLEND]
BAD_CAPS = [RC_VERTEX_ARRAY, 0x1234, RC_LIGHT0 + 8]
floats = st.floats(-4, 4, allow_nan=False, width=32)


class ApiMachine(RuleBasedStateMachine):
    def __init__(self):
        super().__init__()
        self.ctx = Context(32, 24, render=False)
        self.mode = RC_MODELVIEW
        self.stacks = {m: [np.eye(4)] for m in MODES}
        self.palette = False
        self.materials = {0}
        self.current_material = 0
        self.calls = 0

    def teardown(self):
        rcapi.entry.make_current(None)

    def call(self, name, *args, expect=RC_NO_ERROR):
        before = snapshot(self.ctx)
        result = getattr(self.ctx, name)(*args)
        err = self.ctx.rcGetError()
        assert err == expect, f"{name}{args}: error {err:#x}, expected {expect:#x} ({self.ctx.errors.reason})"
        if err != RC_NO_ERROR:
            assert snapshot(self.ctx) == before, f"{name}{args} failed but changed the state"
        self.calls += 1
        return result

    # matrices
    @rule(mode=st.sampled_from(MODES + [RC_MATRIX_PALETTE_OES, 0x1703]))
    def matrix_mode(self, mode):
        if mode == RC_MATRIX_PALETTE_OES:
            expect = RC_NO_ERROR if self.palette else RC_INVALID_OPERATION
        else:
            expect = RC_NO_ERROR if mode in MODES else RC_INVALID_ENUM
        self.call("rcMatrixMode", mode, expect=expect)
        if expect == RC_NO_ERROR:
            self.mode = mode

    def _top(self):
        return self.stacks[self.mode][-1]

    @rule(x=floats, y=floats, z=floats)
    def translate(self, x, y, z):
        self.call("rcTranslatef", x, y, z)
        if self.mode in MODES:
            t = np.eye(4)
            t[:3, 3] = (x, y, z)
            self.stacks[self.mode][-1] = self._top() @ t

    @rule(s=st.floats(0.25, 2, width=32))
    def scale(self, s):
        self.call("rcScalex", int(s * 65536), 65536, int(-s * 65536))
        if self.mode in MODES:
            self.stacks[self.mode][-1] = self._top() @ np.diag([int(s * 65536) / 65536, 1,
                                                                 int(-s * 65536) / 65536, 1])

    @rule()
    def load_identity(self):
        ok = self.mode in MODES or self.palette
        self.call("rcLoadIdentity", expect=RC_NO_ERROR if ok else RC_INVALID_OPERATION)
        if self.mode in MODES:
            self.stacks[self.mode][-1] = np.eye(4)

    @rule(n=st.integers(12, 17))
    def load_matrix(self, n):
        m = np.arange(n, dtype=np.float32) / 7
        ok = n >= 16 and (self.mode in MODES or self.palette)
        expect = RC_INVALID_VALUE if n < 16 else (RC_NO_ERROR if ok else RC_INVALID_OPERATION)
        self.call("rcLoadMatrixf", m, expect=expect)
        if expect == RC_NO_ERROR and self.mode in MODES:
            self.stacks[self.mode][-1] = m[:16].astype(np.float64).reshape(4, 4).T

    @rule()
    def push(self):
        if self.mode not in MODES:
            self.call("rcPushMatrix")
            return
        s = self.stacks[self.mode]
        self.call("rcPushMatrix", expect=RC_STACK_OVERFLOW if len(s) >= 32 else RC_NO_ERROR)
        if len(s) < 32:
            s.append(s[-1].copy())

    @rule()
    def pop(self):
        if self.mode not in MODES:
            self.call("rcPopMatrix")
            return
        s = self.stacks[self.mode]
        self.call("rcPopMatrix", expect=RC_STACK_UNDERFLOW if len(s) == 1 else RC_NO_ERROR)
        if len(s) > 1:
            s.pop()

    # capabilities
    @rule(cap=st.sampled_from(CAPS + BAD_CAPS), on=st.booleans())
    def enable(self, cap, on):
        self.call("rcEnable" if on else "rcDisable", cap,
                  expect=RC_INVALID_ENUM if cap in BAD_CAPS else RC_NO_ERROR)
        if cap == RC_MATRIX_PALETTE_OES:
            self.palette = on

    # viewport and camera
    @rule(w=st.integers(-3, 2051), h=st.integers(-3, 2051))
    def viewport(self, w, h):
        ok = 0 <= w <= 2048 and 0 <= h <= 2048
        self.call("rcViewport", 0, 0, w, h, expect=RC_NO_ERROR if ok else RC_INVALID_VALUE)

    @rule(near=st.floats(-1, 2, width=32), far=st.floats(-1, 100, width=32))
    def perspective(self, near, far):
        ok = near > 0 and far > 0 and near != far
        self.call("rcuPerspective", 45.0, 1.5, near, far, expect=RC_NO_ERROR if ok else RC_INVALID_VALUE)

    # materials
    @rule(name=st.integers(0, 520))
    def bind_material(self, name):
        self.call("rcBindMaterial", name, expect=RC_OUT_OF_MEMORY if name >= 512 else RC_NO_ERROR)
        if name < 512:
            self.materials.add(name)
            self.current_material = name

    @rule(pname=st.sampled_from([RC_SHININESS, RC_SPECULAR_LEVEL, RC_REFLECTION, RC_DIFFUSE, 0x1234]),
          v=floats, face=st.sampled_from([RC_FRONT_AND_BACK, RC_FRONT]))
    def materialf(self, pname, v, face):
        if face != RC_FRONT_AND_BACK or pname in (RC_DIFFUSE, 0x1234):
            expect = RC_INVALID_ENUM
        elif pname in (RC_SHININESS, RC_SPECULAR_LEVEL) and v < 0:
            expect = RC_INVALID_VALUE
        else:
            expect = RC_NO_ERROR
        self.call("rcMaterialf", face, pname, v, expect=expect)

    # lights
    @rule(light=st.integers(0, 8), cone=st.floats(-10, 200, width=32))
    def light_cone(self, light, cone):
        ok_v = 0 <= cone <= 90 or cone == 180
        expect = RC_INVALID_VALUE if not ok_v else (RC_NO_ERROR if light < 8 else RC_INVALID_ENUM)
        self.call("rcLightf", RC_LIGHT0 + light, RC_SPOT_CUTOFF, cone, expect=expect)

    @rule(n=st.integers(0, 5))
    def light_position(self, n):
        self.call("rcLightfv", RC_LIGHT1, RC_POSITION, [1.0] * n,
                  expect=RC_NO_ERROR if n >= 4 else RC_INVALID_VALUE)

    # arrays and drawing
    @rule(size=st.integers(1, 5), type_=st.sampled_from([RC_FLOAT, RC_SHORT, RC_UNSIGNED_INT]),
          stride=st.integers(-4, 16))
    def vertex_pointer(self, size, type_, stride):
        data = np.arange(24, dtype=np.float32)
        if type_ == RC_UNSIGNED_INT:
            expect = RC_INVALID_ENUM
        elif size not in (2, 3, 4) or stride < 0:
            expect = RC_INVALID_VALUE
        else:
            expect = RC_NO_ERROR
        self.call("rcVertexPointer", size, type_, stride, data, expect=expect)

    @rule(on=st.booleans())
    def vertex_array(self, on):
        self.call("rcEnableClientState" if on else "rcDisableClientState", RC_VERTEX_ARRAY)

    @rule(mode=st.sampled_from([RC_TRIANGLES, RC_TRIANGLE_STRIP, RC_QUADS, RC_LINES]),
          first=st.integers(-1, 10), count=st.integers(-1, 12))
    def draw(self, mode, first, count):
        a = self.ctx.arrays[RC_VERTEX_ARRAY]
        if mode == RC_LINES:
            expect = RC_INVALID_ENUM
        elif count < 0 or first < 0:
            expect = RC_INVALID_VALUE
        else:
            expect = RC_NO_ERROR
            # the vertices of the mode's complete primitives are read; a partial one reads none
            used = {RC_TRIANGLES: count // 3 * 3, RC_QUADS: count // 4 * 4}.get(mode, count if count >= 3 else 0)
            if a.enabled and a.pointer is not None and used:
                # the float32 data is converted to the declared type (rcapi.typed's dtype
                # rule): as RC_SHORT its 24 values hold 48 bytes, not the array's 96
                itemsize = 4 if a.type == RC_FLOAT else 2
                nbytes = a.pointer.size * itemsize
                last = first + used - 1
                if last * a.effective_stride + a.size * itemsize > nbytes:
                    expect = RC_INVALID_VALUE
                elif a.type == RC_FLOAT and not self._positions_finite(a, first, used):
                    expect = RC_INVALID_VALUE
        self.call("rcDrawArrays", mode, first, count, expect=expect)

    def _positions_finite(self, a, first, used) -> bool:
        """The drawn vertices' world positions (the model's modelview, then x / w where w is
        not 0) are finite in float32, read from the array's bytes vertex by vertex: a stride
        that is not a multiple of 4 reads floats across value boundaries, and a tiny w from
        such bytes divides a position past float32's range (RC_INVALID_VALUE)."""
        raw = np.asarray(a.pointer).tobytes()
        stride = a.effective_stride
        p = np.zeros((used, 4))
        p[:, 3] = 1.0
        for k in range(used):
            at = (first + k) * stride
            p[k, :a.size] = np.frombuffer(raw[at:at + 4 * a.size], dtype="<f4")
        with np.errstate(all="ignore"):
            world = p @ self.stacks[RC_MODELVIEW][-1].T
            w = world[:, 3:4]
            xyz = np.where(w != 0, world[:, :3] / np.where(w == 0, 1, w), world[:, :3])
        return bool(np.all(np.abs(xyz) <= np.finfo(np.float32).max))

    @rule()
    def finish(self):
        in_static = self.ctx.frame.in_static
        self.call("rcFinish", expect=RC_INVALID_OPERATION if in_static else RC_NO_ERROR)
        if not in_static:
            self.stacks[RC_MODELVIEW][-1] = np.eye(4)
            self.stacks[RC_TEXTURE][-1] = np.eye(4)

    @rule(begin=st.booleans())
    def static_scene(self, begin):
        if begin:
            self.call("rcStaticSceneBegin")
        else:
            built = self.ctx.frame.in_static and any(len(t) for t in self.ctx.frame.pending)
            self.call("rcStaticSceneEnd")
            if built:
                self.stacks[RC_MODELVIEW][-1] = np.eye(4)
                self.stacks[RC_TEXTURE][-1] = np.eye(4)

    @rule(pname=st.sampled_from([RC_MODELVIEW_MATRIX, RC_VIEWPORT, RC_MAX_LIGHTS, 0x1234]))
    def query(self, pname):
        self.call("rcGetFloatv", pname, expect=RC_INVALID_ENUM if pname == 0x1234 else RC_NO_ERROR)

    @invariant()
    def matrices_match_the_model(self):
        for m in MODES:
            got = self.ctx.matrices.stacks[m]
            assert got.depth == len(self.stacks[m])
            np.testing.assert_allclose(got.top, self.stacks[m][-1], rtol=1e-5, atol=1e-5)
        if self.mode in MODES:
            assert self.ctx.matrices.mode == self.mode
        assert self.ctx.materials.current == self.current_material
        assert set(self.ctx.materials.objects) == self.materials


EXAMPLES, SOAK_EXAMPLES = 20, 400
"""Programs of up to 40 steps: ``make test`` runs EXAMPLES (hypothesis keeps the failing ones
in .hypothesis/ and replays them first), ``make soak`` (RCSDK_SOAK=1) SOAK_EXAMPLES."""
ApiMachine.TestCase.settings = settings(
    max_examples=SOAK_EXAMPLES if os.environ.get("RCSDK_SOAK", "") not in ("", "0") else EXAMPLES,
    stateful_step_count=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
TestApiStateMachine = pytest.mark.soak(ApiMachine.TestCase)

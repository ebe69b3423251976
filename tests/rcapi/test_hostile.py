"""Careless and hostile input at the API (issue 19, rows 4 to 8 and 11): non-finite values
never reach the driver, errors below the API are error codes that leave the context usable,
a current context per thread, closed contexts refuse calls, every size is checked before
anything is allocated."""
import threading
import tracemalloc

import numpy as np
import pytest

from rcapi import *  # noqa: F401,F403
from rcapi import Context, ContextClosed
from .rcapi_state import no_error, snapshot
from rcddk.heap import OutOfDeviceMemory

TRI = np.array([[0, 0, -3], [1, 0, -3], [0, 1, -3]], np.float32)
NON_FINITE = [float("nan"), float("inf"), -float("inf"), 1e39]   # 1e39 overflows float32


def draw(v, mode=RC_TRIANGLES, type_=RC_FLOAT):
    rcEnableClientState(RC_VERTEX_ARRAY)
    rcVertexPointer(3, type_, 0, v)
    rcDrawArrays(mode, 0, len(v))


def small_render_context():
    c = Context(32, 24)
    rcuLookAt(0, 0, 0, 0, 0, -1, 0, 1, 0)
    rcuPerspective(60, 32 / 24, 0.1, 10)
    return c


# row 4: one non-finite vertex, a non-finite transform, an int64 array as RC_FLOAT

@pytest.mark.parametrize("bad", NON_FINITE)
def test_a_non_finite_vertex_is_invalid_value_and_draws_nothing(ctx, bad):
    v = TRI.astype(np.float64)
    v[1, 2] = bad
    with np.errstate(over="ignore"):
        as_f32 = v.astype(np.float32)
    for pointer in (v, as_f32):                          # values converted, or float32 memory
        rcEnableClientState(RC_VERTEX_ARRAY)
        rcVertexPointer(3, RC_FLOAT, 0, pointer)
        before = snapshot(ctx)
        rcDrawArrays(RC_TRIANGLES, 0, 3)
        assert rcGetError() == RC_INVALID_VALUE
        rcDrawElements(RC_TRIANGLES, 3, RC_UNSIGNED_BYTE, bytes([0, 1, 2]))
        assert rcGetError() == RC_INVALID_VALUE
        assert snapshot(ctx) == before and len(ctx.pending_triangles()) == 0


@pytest.mark.parametrize("normals,uvs", [(True, False), (False, True)])
def test_non_finite_normals_and_texture_coordinates_draw_nothing(ctx, normals, uvs):
    rcEnableClientState(RC_VERTEX_ARRAY)
    rcVertexPointer(3, RC_FLOAT, 0, TRI)
    bad = np.array([[0, 0, 1], [0, np.nan, 1], [0, 0, 1]], np.float32)
    if normals:
        rcEnableClientState(RC_NORMAL_ARRAY)
        rcNormalPointer(RC_FLOAT, 0, bad)
    if uvs:
        rcEnableClientState(RC_TEXTURE_COORD_ARRAY)
        rcTexCoordPointer(3, RC_FLOAT, 0, bad)
    rcDrawArrays(RC_TRIANGLES, 0, 3)
    assert rcGetError() == RC_INVALID_VALUE
    assert len(ctx.pending_triangles()) == 0


def test_a_non_finite_transform_is_refused_and_an_overflowing_one_draws_nothing(ctx):
    before = snapshot(ctx)
    rcTranslatef(float("nan"), 0, 0)
    rcRotatef(float("inf"), 0, 0, 1)
    rcScalef(1, 1e39, 1)
    rcLoadMatrixf([float("nan")] + [0.0] * 15)
    assert rcGetError() == RC_INVALID_VALUE
    assert snapshot(ctx) == before
    rcScalef(1e30, 1e30, 1e30)     # finite, but the vertices leave float32's range
    rcScalef(1e30, 1e30, 1e30)
    draw(TRI)
    assert rcGetError() == RC_INVALID_VALUE
    assert len(ctx.pending_triangles()) == 0


def test_an_int64_array_passed_as_float_is_read_as_its_values(ctx):
    v = np.array([[0, 0, -3], [1, 0, -3], [0, 1, -3]], np.int64)
    draw(v)
    no_error(ctx)
    np.testing.assert_array_equal(ctx.pending_triangles().vertices[0], v)


def test_frames_after_a_bad_draw_render_and_nothing_accumulates():
    with small_render_context() as c:
        bad = TRI.copy()
        bad[0, 0] = np.nan
        for _ in range(3):
            draw(bad)
            rcFinish()
            assert rcGetError() == RC_INVALID_VALUE
            assert len(c.frame.dynamic) == 0
        draw(TRI)
        rcFinish()
        no_error(c)
        img = rcReadPixels(0, 0, 32, 24, RC_RGB, RC_UNSIGNED_BYTE)
        assert img.max() > 0                                    # the good triangle is seen


def test_an_error_inside_rcFinish_is_a_code_and_consumes_the_frame(monkeypatch):
    with small_render_context() as c:
        draw(TRI)
        rcFinish()
        good = rcReadPixels(0, 0, 32, 24, RC_RGB, RC_UNSIGNED_BYTE)

        def refuse(*a, **k):
            raise ValueError("refused by the test")
        monkeypatch.setattr(c.driver, "render", refuse)
        draw(TRI)
        rcTranslatef(1, 0, 0)
        rcFinish()                                              # no exception
        assert rcGetError() == RC_INVALID_VALUE
        assert len(c.frame.dynamic) == 0 and rcGetFloatv(RC_MODELVIEW_MATRIX)[12] == 0
        assert not rcReadPixels(0, 0, 32, 24, RC_RGB, RC_UNSIGNED_BYTE).any()  # no image
        monkeypatch.undo()
        draw(TRI)
        rcFinish()
        no_error(c)
        np.testing.assert_array_equal(rcReadPixels(0, 0, 32, 24, RC_RGB, RC_UNSIGNED_BYTE), good)


def test_an_error_inside_rcStaticSceneEnd_closes_the_scene_and_keeps_the_previous(monkeypatch):
    with small_render_context() as c:
        rcStaticSceneBegin()
        draw(TRI)
        rcStaticSceneEnd()
        no_error(c)
        rcFinish()
        first = rcReadPixels(0, 0, 32, 24, RC_RGB, RC_UNSIGNED_BYTE)
        real = c.driver.set_static
        calls = []

        def full(tris):
            calls.append(len(tris) if tris is not None else 0)
            if len(calls) == 1:
                raise OutOfDeviceMemory("full (the test)")
            real(tris)
        monkeypatch.setattr(c.driver, "set_static", full)
        rcStaticSceneBegin()
        draw(TRI + np.float32([-1, -1, 0]))
        rcStaticSceneEnd()                                       # no exception
        assert rcGetError() == RC_OUT_OF_MEMORY
        assert not c.frame.in_static and c.frame.pending == [] and len(c.frame.static) == 1
        assert calls == [2, 1]                                   # the previous scene put back
        rcFinish()
        no_error(c)
        np.testing.assert_array_equal(rcReadPixels(0, 0, 32, 24, RC_RGB, RC_UNSIGNED_BYTE), first)


# row 5: a current context per thread

def test_each_thread_draws_into_its_own_current_context():
    frames, barrier, errors = {}, threading.Barrier(2), []

    def worker(k):
        try:
            with Context(16, 16, render=False) as c:
                mine = []
                for i in range(40):
                    barrier.wait(timeout=30)
                    draw(TRI + np.float32([k, i, 0]))
                    barrier.wait(timeout=30)                     # both have drawn
                    rcFinish()
                    mine.append(c.last_frame.triangles.vertices.copy())
                frames[k] = mine
        except Exception as e:  # reported by the main thread
            errors.append(e)
            barrier.abort()
    threads = [threading.Thread(target=worker, args=(k,)) for k in (10, 20)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=60)
    assert not errors
    for k, mine in frames.items():
        for i, v in enumerate(mine):
            np.testing.assert_array_equal(v, (TRI + np.float32([k, i, 0]))[None])


def test_two_threads_render_their_own_images():
    def scene(k):
        draw(TRI + np.float32([0.4 * k - 0.6, 0, 0]))

    refs = {}
    for k in (0, 2):
        with small_render_context():
            scene(k)
            rcFinish()
            refs[k] = rcReadPixels(0, 0, 32, 24, RC_RGB, RC_UNSIGNED_BYTE)
    assert not np.array_equal(refs[0], refs[2])
    got, errors = {0: [], 2: []}, []

    def worker(k):
        try:
            with small_render_context():
                for _ in range(4):
                    scene(k)
                    rcFinish()
                    got[k].append(rcReadPixels(0, 0, 32, 24, RC_RGB, RC_UNSIGNED_BYTE))
        except Exception as e:
            errors.append(e)
    threads = [threading.Thread(target=worker, args=(k,)) for k in (0, 2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=300)
    assert not errors
    for k in (0, 2):
        assert len(got[k]) == 4
        for img in got[k]:
            np.testing.assert_array_equal(img, refs[k])


# row 6: a closed context

def test_a_closed_context_refuses_every_call():
    c = Context(16, 16, render=False)
    c.close()
    with pytest.raises(ContextClosed, match="rcFinish.*closed"):
        rcFinish()                                                # it is still current
    with pytest.raises(ContextClosed, match="rcReadPixels"):
        c.rcReadPixels(0, 0, 16, 16, RC_RGB, RC_UNSIGNED_BYTE)
    with pytest.raises(ContextClosed):
        rcDrawArrays(RC_TRIANGLES, 0, 3)
    c.close()                                                     # twice is harmless
    with Context(16, 16, render=False) as d:
        rcFinish()
        no_error(d)
    with pytest.raises(ContextClosed):
        d.rcGetError()


# row 7 and 8: sizes checked before anything is allocated

def _peak(fn):
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_a_huge_draw_count_is_rejected_at_once(ctx):
    rcEnableClientState(RC_VERTEX_ARRAY)
    rcVertexPointer(3, RC_FLOAT, 0, TRI)
    for mode in (RC_TRIANGLES, RC_TRIANGLE_STRIP, RC_TRIANGLE_FAN, RC_QUADS):
        assert _peak(lambda mode=mode: rcDrawArrays(mode, 0, 10 ** 9)) < 1 << 20
        assert rcGetError() == RC_INVALID_VALUE
    assert _peak(lambda: rcDrawArrays(RC_TRIANGLES, 10 ** 12, 3)) < 1 << 20
    assert rcGetError() == RC_INVALID_VALUE
    rcDisableClientState(RC_VERTEX_ARRAY)                        # draws nothing, allocates nothing
    assert _peak(lambda: rcDrawArrays(RC_TRIANGLES, 0, 10 ** 9)) < 1 << 20
    no_error(ctx)
    rcEnableClientState(RC_VERTEX_ARRAY)
    rcDrawArrays(RC_TRIANGLES, 0, 5)                             # the unused trailing vertices
    no_error(ctx)
    assert len(ctx.pending_triangles()) == 1


def test_read_pixels_sizes_are_checked_against_the_surface(ctx):
    for w, h in ((2 ** 31, 1), (1, 2 ** 31), (100000, 100000), (65, 48), (64, 49), (-1, 1)):
        assert _peak(lambda w=w, h=h: rcReadPixels(0, 0, w, h, RC_RGB, RC_UNSIGNED_BYTE)) < 1 << 20
        assert rcGetError() == RC_INVALID_VALUE, (w, h)
    assert rcReadPixels(0, 0, 64, 48, RC_RGBA, RC_UNSIGNED_BYTE).shape == (48, 64, 4)
    rcViewport(0, 0, 100, 80)                                   # a frame larger than the surface
    rcFinish()
    no_error(ctx)


def test_buffer_data_beyond_the_bound_is_out_of_memory(ctx):
    rcBindBuffer(RC_ARRAY_BUFFER, 1)
    before = snapshot(ctx)
    for size in (10 ** 12, 2 ** 31):
        assert _peak(lambda size=size: rcBufferData(RC_ARRAY_BUFFER, size, None, RC_STATIC_DRAW)) < 1 << 20
        assert rcGetError() == RC_OUT_OF_MEMORY
    assert snapshot(ctx) == before
    rcBufferData(RC_ARRAY_BUFFER, 36, TRI, RC_STATIC_DRAW)
    no_error(ctx)
    assert rcGetBufferParameteriv(RC_ARRAY_BUFFER, RC_BUFFER_SIZE)[0] == 36


def test_more_names_than_exist_are_out_of_memory_at_once(ctx):
    before = snapshot(ctx)
    for gen in (rcGenBuffers, rcGenTextures, rcGenMaterials):
        assert _peak(lambda gen=gen: gen(2 ** 32)) < 1 << 20
        assert rcGetError() == RC_OUT_OF_MEMORY
    assert snapshot(ctx) == before


# row 11: non-finite float parameters

@pytest.mark.parametrize("bad", NON_FINITE)
def test_non_finite_float_parameters_are_invalid_value(ctx, bad):
    before = snapshot(ctx)
    calls = [
        lambda: rcMaterialf(RC_FRONT_AND_BACK, RC_SHININESS, bad),
        lambda: rcMaterialfv(RC_FRONT_AND_BACK, RC_DIFFUSE, [bad, 0, 0, 1]),
        lambda: rcMaterialfv(RC_FRONT_AND_BACK, RC_REFLECTION, [bad]),
        lambda: rcColor4f(1, bad, 1, 1),
        lambda: rcLightfv(RC_LIGHT0, RC_DIFFUSE, [1, 1, bad, 1]),
        lambda: rcLightfv(RC_LIGHT0, RC_POSITION, [0, bad, 1, 1]),
        lambda: rcLightfv(RC_LIGHT0, RC_SPOT_DIRECTION, [0, bad, 1]),
        lambda: rcLightf(RC_LIGHT0, RC_LINEAR_ATTENUATION, bad),
        lambda: rcClearColor(bad, 0, 0, 1),
        lambda: rcuLookAt(0, 0, bad, 0, 0, 0, 0, 1, 0),
        lambda: rcuPerspective(bad, 1, 0.1, 10),
        lambda: rcFrustumf(-1, 1, -1, 1, 1, bad),
        lambda: rcTexParameterf(RC_TEXTURE_2D, RC_TEXTURE_WRAP_S, bad),
        lambda: rcMultMatrixf([1.0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, bad, 0, 0, 1]),
        lambda: rcMaterialfv(RC_FRONT_AND_BACK, RC_AMBIENT, np.array([bad, 0, 0], np.float64)),
    ]
    for i, call in enumerate(calls):
        call()
        assert rcGetError() == RC_INVALID_VALUE, i
    assert snapshot(ctx) == before


def test_a_light_transformed_out_of_range_is_refused(ctx):
    rcScalef(1e30, 1e30, 1e30)
    before = snapshot(ctx)
    rcLightfv(RC_LIGHT0, RC_POSITION, [1e10, 0, 0, 1])
    assert rcGetError() == RC_INVALID_VALUE
    assert snapshot(ctx) == before


def test_messages_name_constants_and_plain_numbers(ctx):
    rcVertexPointer(3, RC_UNSIGNED_INT, 0, TRI)
    assert "RC_UNSIGNED_INT" in ctx.errors.why and "RC_FLOAT" in ctx.errors.why
    rcGetError()
    rcMaterialfv(RC_FRONT_AND_BACK, RC_DIFFUSE, np.array([np.nan, 0, 0]))
    assert "nan" in ctx.errors.why and "np." not in ctx.errors.why
    rcGetError()
    rcuLookAt(np.float64(1), 0, 0, 1, 0, 0, 0, 1, 0)
    assert "(1.0, 0.0, 0.0)" in ctx.errors.why and "np." not in ctx.errors.why

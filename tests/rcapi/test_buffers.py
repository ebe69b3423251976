"""Buffer objects (API.md 1) and arrays / indices sourced from them."""
import numpy as np

from rcapi import *  # noqa: F401,F403
from .rcapi_state import no_error, snapshot

TRI = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], np.float32)


def test_names_and_existence(ctx):
    assert rcIsBuffer(0)
    a = rcGenBuffers(3)
    assert a == [1, 2, 3] and all(rcIsBuffer(n) for n in a)
    rcDeleteBuffers(1, [2])
    assert not rcIsBuffer(2)
    assert rcGenBuffers(2) == [2, 4]
    out = np.zeros(1, np.uint32)
    rcGenBuffers(1, out)
    assert out[0] == 5
    rcGenBuffers(-1)
    assert rcGetError() == RC_INVALID_VALUE
    rcDeleteBuffers(-1, [])
    assert rcGetError() == RC_INVALID_VALUE
    rcDeleteBuffers(2, [0, 77])          # ignored
    no_error(ctx)


def test_bind_data_subdata_errors(ctx):
    before = snapshot(ctx)
    rcBindBuffer(0x1234, 1)
    assert rcGetError() == RC_INVALID_ENUM
    rcBufferData(RC_ARRAY_BUFFER, 16, None, RC_STATIC_DRAW)
    assert rcGetError() == RC_INVALID_OPERATION
    assert snapshot(ctx) == before
    rcBindBuffer(RC_ARRAY_BUFFER, 7)
    assert rcIsBuffer(7) and rcGetIntegerv(RC_ARRAY_BUFFER_BINDING)[0] == 7
    assert rcGetBufferParameteriv(RC_ARRAY_BUFFER, RC_BUFFER_SIZE)[0] == 0
    assert rcGetBufferParameteriv(RC_ARRAY_BUFFER, RC_BUFFER_USAGE)[0] == RC_STATIC_DRAW
    rcBufferData(RC_ARRAY_BUFFER, 16, None, 0x1234)
    assert rcGetError() == RC_INVALID_ENUM
    rcBufferData(RC_ARRAY_BUFFER, 0, None, RC_STATIC_DRAW)
    assert rcGetError() == RC_INVALID_VALUE
    rcBufferData(RC_ARRAY_BUFFER, 16, bytes(8), RC_STATIC_DRAW)   # data shorter than size
    assert rcGetError() == RC_INVALID_VALUE
    rcBufferData(RC_ARRAY_BUFFER, 16, None, RC_STATIC_DRAW)       # NULL data: zeroed store
    assert rcGetBufferParameteriv(RC_ARRAY_BUFFER, RC_BUFFER_SIZE)[0] == 16
    rcBufferSubData(RC_ARRAY_BUFFER, 0, 4, bytes(4))
    assert rcGetError() == RC_INVALID_OPERATION                  # STATIC_DRAW
    rcBufferData(RC_ARRAY_BUFFER, 16, bytes(range(16)), RC_DYNAMIC_DRAW)
    rcBufferSubData(RC_ARRAY_BUFFER, 12, 4, b"abcd")
    assert bytes(ctx.buffers.objects[7].store[12:]) == b"abcd"
    rcBufferSubData(RC_ARRAY_BUFFER, 14, 4, b"abcd")
    assert rcGetError() == RC_INVALID_VALUE
    rcBufferSubData(RC_ARRAY_BUFFER, -1, 4, b"abcd")
    assert rcGetError() == RC_INVALID_VALUE
    rcBufferSubData(RC_ARRAY_BUFFER, 0, 4, None)
    assert rcGetError() == RC_INVALID_VALUE
    rcGetBufferParameteriv(RC_ARRAY_BUFFER, 0x1234)
    assert rcGetError() == RC_INVALID_ENUM
    rcGetBufferParameteriv(RC_ELEMENT_ARRAY_BUFFER, RC_BUFFER_SIZE)
    assert rcGetError() == RC_INVALID_OPERATION
    no_error(ctx)


def test_vertex_and_element_buffers(ctx):
    vbo, ebo = rcGenBuffers(2)
    rcBindBuffer(RC_ARRAY_BUFFER, vbo)
    rcVertexPointer(3, RC_FLOAT, 0, 0)
    assert rcGetError() == RC_INVALID_OPERATION               # no store yet
    data = np.concatenate([np.zeros(4, np.float32), TRI.ravel()])
    rcBufferData(RC_ARRAY_BUFFER, data.nbytes, data, RC_DYNAMIC_DRAW)
    rcVertexPointer(3, RC_FLOAT, 0, data.nbytes)
    assert rcGetError() == RC_INVALID_VALUE                   # offset past the store
    rcVertexPointer(3, RC_FLOAT, 12, 16)                      # offset 16 bytes
    assert rcGetIntegerv(RC_VERTEX_ARRAY_BUFFER_BINDING)[0] == vbo
    rcBindBuffer(RC_ELEMENT_ARRAY_BUFFER, ebo)
    rcBufferData(RC_ELEMENT_ARRAY_BUFFER, 8, np.array([9, 9, 0, 1, 2, 1, 3, 2], np.uint8),
                 RC_STATIC_DRAW)
    rcEnableClientState(RC_VERTEX_ARRAY)
    rcDrawElements(RC_TRIANGLES, 6, RC_UNSIGNED_BYTE, 2)      # byte offset 2
    t = ctx.pending_triangles()
    np.testing.assert_allclose(t.vertices, TRI[[[0, 1, 2], [1, 3, 2]]])
    # GL semantics: the array keeps reading the object after unbinding, and sees new data
    rcBindBuffer(RC_ARRAY_BUFFER, 0)
    rcBufferSubData(RC_ELEMENT_ARRAY_BUFFER, 2, 3, bytes([3, 3, 3]))
    ctx.frame.dynamic = []
    rcDrawElements(RC_TRIANGLES, 3, RC_UNSIGNED_BYTE, 2)
    assert rcGetError() == RC_INVALID_OPERATION               # the element buffer is STATIC_DRAW
    np.testing.assert_allclose(ctx.pending_triangles().vertices, TRI[[[0, 1, 2]]])
    mv = rcGetPointerv(RC_VERTEX_ARRAY_POINTER)
    assert isinstance(mv, memoryview) and len(mv) == data.nbytes - 16
    rcDrawElements(RC_TRIANGLES, 3, RC_UNSIGNED_BYTE, 7)      # past the element store
    assert rcGetError() == RC_INVALID_VALUE
    # deleting the buffer unbinds it and resets the arrays sourced from it
    rcDeleteBuffers(1, [vbo])
    assert rcGetPointerv(RC_VERTEX_ARRAY_POINTER) is None
    assert rcGetIntegerv(RC_VERTEX_ARRAY_BUFFER_BINDING)[0] == 0
    rcDeleteBuffers(1, [ebo])
    assert rcGetIntegerv(RC_ELEMENT_ARRAY_BUFFER_BINDING)[0] == 0
    no_error(ctx)

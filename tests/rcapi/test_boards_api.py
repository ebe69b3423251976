"""Several boards at the API: a device list changes nothing else for the application; the
boards are counted and named; a board that stops answering fails that rcFinish with
RC_INVALID_OPERATION and a reason naming it, and the next frame renders on the boards left
with the same image, the application uploading nothing again."""
import numpy as np
import pytest

from rcapi import *  # noqa: F401,F403
from rcapi import Context
from rchal.transport import StreamClosed

QUAD = np.array([-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0], np.float32)


def draw_frame() -> np.ndarray:
    rcuLookAt(0, 0.3, 2, 0, 0, 0, 0, 1, 0)
    rcEnable(RC_LIGHTING)
    rcEnable(RC_LIGHT0)
    rcLightfv(RC_LIGHT0, RC_POSITION, [0.5, 1, 3, 1])
    rcEnableClientState(RC_VERTEX_ARRAY)
    rcVertexPointer(3, RC_FLOAT, 0, QUAD)
    rcDrawArrays(RC_QUADS, 0, 4)
    rcFinish()
    return rcReadPixels(0, 0, 64, 72, RC_RGB, RC_UNSIGNED_BYTE)


def setup_view() -> None:
    rcMatrixMode(RC_PROJECTION)
    rcuPerspective(60, 64 / 72, 0.1, 10)
    rcMatrixMode(RC_MODELVIEW)


@pytest.fixture(scope="module")
def one() -> np.ndarray:
    with Context(64, 72):
        setup_view()
        img = draw_frame()
        assert rcGetError() == RC_NO_ERROR and rcGetIntegerv(RC_BOARD_COUNT)[0] == 1
        return img


def test_a_device_list_renders_the_one_boards_image_and_counts_its_boards(one, monkeypatch) -> None:
    monkeypatch.setenv("RC_DEVICE", "inproc://, inproc://, inproc://")
    with Context(64, 72) as ctx:
        setup_view()
        assert rcGetIntegerv(RC_BOARD_COUNT)[0] == 3
        assert rcGetString(RC_BOARDS).splitlines() == [f"board {i} (inproc://), 100 MHz" for i in range(3)]
        img = draw_frame()
        assert rcGetError() == RC_NO_ERROR and np.array_equal(img, one)
        figures = ctx.last_frame.boards
        assert [c.blocks for c in figures.cards] == [1, 1, 3] and figures.bytes_broadcast > 0


def test_a_lost_board_fails_one_frame_through_rcgeterror_and_the_next_renders_on_the_rest(one) -> None:
    with Context(64, 72, device=["inproc://", "inproc://"]) as ctx:
        setup_view()
        assert np.array_equal(draw_frame(), one)
        uploads = ctx.driver.static_uploads
        lost = ctx.driver.boards.cards[1].hal.transport

        def pulled(*_args, **_kw):
            raise StreamClosed("the cable was pulled")
        lost.write_regs = lost.write_mem = lost.read_regs = lost.read_mem = pulled
        draw_frame()
        assert rcGetError() == RC_INVALID_OPERATION
        assert "board 1 (inproc://): StreamClosed: the cable was pulled" in rcGetErrorReason()
        assert rcGetIntegerv(RC_BOARD_COUNT)[0] == 1
        img = draw_frame()
        assert rcGetError() == RC_NO_ERROR and np.array_equal(img, one)
        assert ctx.driver.static_uploads == uploads

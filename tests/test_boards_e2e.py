"""Several boards over socket:// (each a ``python -m rcdevice_sim serve`` process): the image
of two servers equals one in-process board's, each server announces its clock in INFO, and a
server killed between frames fails the next frame within 2 s with an error naming it; the
frame after renders on the server left, with nothing uploaded again."""
from __future__ import annotations

import time

import numpy as np
import pytest

from rchal import open_hals
from rcddk.boards import BoardLost
from rcddk.driver import Driver

from .rcddk.test_boards_driver import boards, frames, setup
from .test_transports_e2e import Server

pytestmark = pytest.mark.e2e


def test_two_servers_render_one_boards_image_and_a_killed_one_fails_one_frame_within_2_s() -> None:
    w, h = 96, 80
    _, (one,) = frames(boards(1), w, h)
    a, b = Server("--tcp", "127.0.0.1:0", "--clock-mhz", "84"), Server("--tcp", "127.0.0.1:0")
    try:
        hals = open_hals(f"{a.url}?timeout=60,{b.url}?timeout=60")
        assert [h.transport.info.clock_mhz for h in hals] == [84, 100]
        d = Driver(hals, w, h)
        assert [c.clock_mhz for c in d.boards.cards] == [84, 100]
        setup(d, w, h)
        assert np.array_equal(d.render(), one)
        static = ("node", "list", "primitive", "primitive_info")
        uploaded = {name: d.regions[name].bytes_written for name in static}
        b.proc.kill()
        b.proc.wait(5)
        t0 = time.monotonic()
        with pytest.raises(BoardLost, match=rf"board 1 \({b.url}"):
            d.render()
        assert time.monotonic() - t0 < 2.0
        assert d.board_count == 1
        img = d.render()
        assert np.array_equal(img, one)
        assert [c.blocks for c in d.board_figures.cards] == [h // 16]
        assert {name: d.regions[name].bytes_written for name in static} == uploaded
        assert d.static_uploads == 1
        d.close()
    finally:
        a.stop()
        b.stop()

"""The driver over several in-process boards (HARDWARE.md 8): the broadcast, the per-card
CONTROL words, cards with no blocks left alone, the image equal to one board's, a height
not a multiple of 16, the figures of a frame, a board's clock, and the split settling at
the boards' speed ratio under a deterministic tick source (a board whose ticks read double).
"""
from __future__ import annotations

import math
import time

import numpy as np
import pytest

from rchal import Hal
from rchal.spec.registers import CONTROL, REPORT, SIMX
from rchal.transport import Transport
from rchal.transports.inproc import InprocTransport
from rcddk.boards import BLOCK_LINES, BoardLost, elapsed_us
from rcddk.driver import Driver
from rcddk.scene import Camera, Light, Material, TriangleSet
from rcdevice_sim.device import Device

REPORT_TICKS = REPORT.addr("tick_count")


class Recording(Transport):
    """Passes everything to ``inner``; logs the register writes and memory writes, and reads
    REPORT.tick_count multiplied by ``tick_scale`` (a slower board, deterministically)."""

    def __init__(self, inner: Transport, tick_scale: int = 1) -> None:
        self.inner, self.tick_scale = inner, tick_scale
        self.url = inner.url
        self.regs: list[tuple[int, np.ndarray]] = []
        self.mem: list[tuple[int, bytes]] = []

    def read_regs(self, addr: int, count: int) -> np.ndarray:
        out = self.inner.read_regs(addr, count).copy()
        if addr <= REPORT_TICKS < addr + 4 * count:
            out[(REPORT_TICKS - addr) // 4] *= self.tick_scale
        return out

    def write_regs(self, addr: int, words: np.ndarray) -> None:
        self.regs.append((addr, np.array(words, dtype=np.uint32)))
        self.inner.write_regs(addr, words)

    def read_mem(self, addr: int, nbytes: int, progress=None) -> np.ndarray:
        return self.inner.read_mem(addr, nbytes, progress)

    def write_mem(self, addr: int, data: np.ndarray, progress=None) -> None:
        self.mem.append((addr, np.asarray(data).tobytes()))
        self.inner.write_mem(addr, data, progress)

    def mem_size(self) -> int:
        return self.inner.mem_size()

    def controls(self) -> list[dict]:
        return [CONTROL.unpack(w) for a, w in self.regs if a == CONTROL.offset()]


def boards(n: int, **device) -> list[Recording]:
    return [Recording(InprocTransport(Device(memory_bytes=32 << 20, **device))) for _ in range(n)]


def camera(w: int, h: int, eye=(0.3, 0.4, 4.0)) -> Camera:
    near = 0.1
    vh = 2 * near * math.tan(math.radians(30))
    return Camera(eye, (0, 0, 0), (0, 1, 0), near, vh * w / h, vh)


def scene() -> TriangleSet:
    """A lit, shadowed sphere-ish fan of triangles over a floor: edges in every band."""
    rng = np.random.default_rng(7)
    tris = rng.uniform(-1.2, 1.2, (60, 3, 3)).astype(np.float32)
    floor = np.array([[[-3, -1.3, -3], [3, -1.3, -3], [3, -1.3, 3]], [[-3, -1.3, -3], [3, -1.3, 3], [-3, -1.3, 3]]],
                     np.float32)
    v = np.concatenate([tris, floor])
    return TriangleSet(v, material=np.array([1] * 60 + [2, 2]))


def setup(d: Driver, w: int, h: int) -> None:
    """The camera, a shadowing light, a shiny and a reflecting material, the static scene."""
    d.camera = camera(w, h)
    d.options.shadow = True
    d.lights = [Light(position=(2.0, 3.0, 4.0))]
    d.set_material(1, Material((0.2, 0.1, 0.1), (0.8, 0.3, 0.2), (0.5, 0.5, 0.5), shininess=20.0))
    d.set_material(2, Material((0.1, 0.1, 0.1), (0.6, 0.6, 0.6), (0, 0, 0), reflectance=0.3))
    d.set_static(scene())


def frames(transports: list[Transport], w: int, h: int, n: int = 1, precision: str | None = None) -> tuple:
    hals = [Hal(t) for t in transports]
    d = Driver(hals if len(hals) > 1 else hals[0], w, h, precision=precision)
    setup(d, w, h)
    images = [d.render() for _ in range(n)]
    return d, images


def test_one_hal_in_a_list_is_the_one_board_driver_command_for_command() -> None:
    (a,), (b,) = boards(1), boards(1)
    frames([a], 64, 40)
    d = Driver([Hal(b)], 64, 40)
    assert d.boards is None
    setup(d, 64, 40)
    d.render()
    assert [(x, w.tolist()) for x, w in a.regs] == [(x, w.tolist()) for x, w in b.regs]
    assert a.mem == b.mem


@pytest.mark.parametrize("n", [2, 3, 4])
def test_several_boards_render_the_one_boards_image_bit_for_bit(n: int) -> None:
    _, (one,) = frames(boards(1), 96, 80)
    d, imgs = frames(boards(n), 96, 80, n=3)  # three frames: the split moves between them
    for img in imgs:
        assert img.shape == one.shape and np.array_equal(img, one)


def test_every_write_but_control_goes_to_every_card_and_control_per_card() -> None:
    cards = boards(2)
    d, _ = frames(cards, 64, 96)            # B = 6: [3, 3]
    a, b = cards
    assert a.mem == b.mem and len(a.mem) > 0
    not_control = lambda t: [(x, w.tolist()) for x, w in t.regs  # noqa: E731
                             if x not in (CONTROL.offset(), SIMX.addr("first_row"))]
    assert not_control(a) == not_control(b)
    (ca,), (cb,) = a.controls(), b.controls()
    assert (ca["height"], cb["height"]) == (3 * BLOCK_LINES, 3 * BLOCK_LINES)
    assert ca["start_y"] == cb["start_y"]    # a model card keeps the full frame's start.y ...
    first_rows = [[int(w[0]) for x, w in t.regs if x == SIMX.addr("first_row")] for t in cards]
    assert first_rows == [[], [48]]          # ... and takes its first line in SIMX.first_row


def test_cards_with_no_blocks_are_not_started() -> None:
    cards = boards(4)
    d, _ = frames(cards, 32, 48)            # B = 3: [0, 0, 0, 3]
    assert [len(t.controls()) for t in cards] == [0, 0, 0, 1]
    assert cards[3].controls()[0]["height"] == 48


def test_a_height_not_a_multiple_of_16_is_padded_to_whole_blocks_and_cropped() -> None:
    _, (one,) = frames(boards(1), 40, 37)
    d, (img,) = frames(boards(2), 40, 37)
    assert d.surface == (40, 48)            # three blocks: 16 + 32 lines rendered
    assert [c["height"] for t in d.boards.cards for c in t.hal.transport.controls()] == [16, 32]
    assert img.shape == (37, 40, 3) and np.array_equal(img, one)


def test_the_figures_of_a_frame_name_each_cards_blocks_ticks_and_board_time() -> None:
    d, _ = frames(boards(2, clock_mhz=None), 64, 64, n=2)
    f = d.board_figures
    assert [c.blocks for c in f.cards] in ([2, 2], [1, 3], [3, 1])
    for c in f.cards:
        assert c.clock_mhz == 100 and c.ticks > 0
        assert c.board_us == elapsed_us(c.ticks, 100) == c.ticks * 4096 / 100
    assert f.control_bytes >= 2 * 4 * CONTROL.dwords and f.readback_bytes == 4 * 64 * 64
    assert 0 < f.bytes_broadcast
    assert d.board_count == 2 and len(d.board_names()) == 2


def test_a_slower_board_loses_blocks_until_the_split_matches_the_speeds() -> None:
    """Uniform work per line (a plane filling the view), one board's ticks read double:
    B = 30 starts at 15 / 15 and reaches 20 / 10 by the 5th frame, and stays there."""
    fast, slow = boards(2)
    slow.tick_scale = 2
    hals = [Hal(fast), Hal(slow)]
    d = Driver(hals, 64, 480)
    d.camera = Camera((0, 0, 1), (0, 0, 0), (0, 1, 0), 0.1, 0.05, 0.05)
    wall = np.array([[[-9, -9, 0], [9, -9, 0], [9, 9, 0]], [[-9, -9, 0], [9, 9, 0], [-9, 9, 0]]], np.float32)
    d.set_static(TriangleSet(wall, material=np.array([0, 0])))
    splits = []
    for _ in range(10):
        d.render()
        splits.append([c.blocks for c in d.board_figures.cards])
    assert splits[0] == [15, 15]
    assert splits[5:] == [[20, 10]] * 5


def test_a_device_given_a_clock_reports_it_and_paces_its_ticks() -> None:
    cards = boards(2, clock_mhz=42)
    d, _ = frames(cards, 32, 32)
    assert [c.clock_mhz for c in d.boards.cards] == [42, 42]
    assert int(Hal(cards[0]).read_field(SIMX, "clock_mhz")) == 42
    f = d.board_figures
    # the ticks are the paced frame time at 42 MHz: its estimate is the card's own time
    for c in f.cards:
        assert 0 < c.board_us <= 1e6 * c.seconds * 1.01 + 4096 / 42


def test_the_vendors_f24_start_y_changes_few_pixels_and_only_at_vertical_edges() -> None:
    """A real board gets start.y = f24(start_y + pixel_size_y * first line): the band's rays
    move by that rounding (here up to 0.0003 pixel, 0.002 at 800 x 480). The pixels it changes are at most
    2 % of the image, each one where the one-board image changes from the row above or below
    (an edge the rays straddle), by any amount there (a ray that now misses an edge)."""
    w, h = 160, 128
    _, (one,) = frames(boards(1), w, h)
    hals = [Hal(t) for t in boards(4)]
    d = Driver(hals, w, h)
    for card in d.boards.cards:
        card.exact_rows = False
    setup(d, w, h)
    img = d.render()
    changed = (img != one).any(-1)
    assert changed.mean() <= 0.02
    padded = np.pad(one.astype(int), ((1, 1), (0, 0), (0, 0)), mode="edge")
    edge = (padded[:-2] != one).any(-1) | (padded[2:] != one).any(-1)
    assert not (changed & ~edge).any()
    band0 = d.board_figures.cards[0].blocks * BLOCK_LINES
    assert not changed[:band0].any()          # the first card's start.y is the frame's own


@pytest.mark.parametrize("n", [2, 3])
def test_super_sampled_bands_are_the_one_boards_image(n: int) -> None:
    """With OPTION.super_sampling the model renders each band's sample rows from row
    2 * first_row of the full sample grid."""
    def render(transports):
        hals = [Hal(t) for t in transports]
        d = Driver(hals if len(hals) > 1 else hals[0], 48, 64)
        d.options.super_sampling = True
        setup(d, 48, 64)
        return d.render()
    assert np.array_equal(render(boards(n)), render(boards(1)))


class Stalling(Recording):
    """A board whose CONTROL write takes ``stall`` seconds (a frame far too long)."""

    stall = 0.0

    def write_regs(self, addr: int, words: np.ndarray) -> None:
        if addr == CONTROL.offset():
            time.sleep(self.stall)
        super().write_regs(addr, words)


def test_a_card_that_does_not_finish_within_the_frames_one_timeout_is_named_and_dropped() -> None:
    fast, slow = boards(1)[0], Stalling(InprocTransport(Device(memory_bytes=32 << 20)))
    d = Driver([Hal(fast), Hal(slow)], 32, 32)
    setup(d, 32, 32)
    d.render()
    slow.stall = 2.0
    with pytest.raises(BoardLost, match=r"board 1 \(inproc://\).*did not finish its band \(lines 16..31\) "
                                        r"within the frame's timeout of 0.2 s"):
        d.render(timeout=0.2)
    assert d.board_count == 1
    _, (one,) = frames(boards(1), 32, 32)
    assert np.array_equal(d.render(), one)

"""The driver's frame: handshake order, upload economy, padding and cropping, timeouts."""
import math

import numpy as np
import pytest

from rchal import Hal, open_hal
from rchal.hal import DeviceTimeout
from rchal.spec.registers import BLOCKS, CONTROL
from rchal.testing import SilentBoard
from rcddk.driver import Driver
from rcddk.scene import Camera, Material, TriangleSet


class RecordingTransport(SilentBoard):
    """A device that never finishes: records the order of register writes."""

    def __init__(self):
        self.writes = []
        self.regs = {}

    def read_regs(self, addr, count):
        return np.array([self.regs.get(addr + 4 * i, 0) for i in range(count)], dtype=np.uint32)

    def write_regs(self, addr, words):
        self.writes.append(addr)
        for i, w in enumerate(words):
            self.regs[addr + 4 * i] = int(w)


def block_of(addr):
    for b in BLOCKS:
        for i in range(b.count):
            if b.offset(i) <= addr < b.offset(i) + 4 * b.dwords:
                return b.name
    return hex(addr)


def quad(z=0.0, size=1.0, offset=(0.0, 0.0)):
    x0, y0 = offset
    v = np.array([[[x0 - size, y0 - size, z], [x0 + size, y0 - size, z], [x0 + size, y0 + size, z]],
                  [[x0 - size, y0 - size, z], [x0 + size, y0 + size, z], [x0 - size, y0 + size, z]]],
                 np.float32)
    return TriangleSet(v, material=np.array([1, 1]))


def camera(w, h, fov=60.0, eye=(0, 0, 4)):
    near = 0.1
    vh = 2 * near * math.tan(math.radians(fov / 2))
    return Camera(eye, (0, 0, 0), (0, 1, 0), near, vh * w / h, vh)


def test_handshake_order_and_timeout_names_the_register():
    t = RecordingTransport()
    d = Driver(Hal(t), 64, 32)
    d.camera = camera(64, 32)
    d.set_static(quad())
    t.writes.clear()
    with pytest.raises(DeviceTimeout, match=r"CONTROL\.end"):
        d.render(timeout=0.05)
    order = [block_of(a) for a in t.writes]
    assert order[-1] == "CONTROL", order
    first = {name: order.index(name) for name in ("OPTION", "LIGHT", "AST", "CONFIG", "CONTROL")}
    assert first["OPTION"] < first["LIGHT"] < first["AST"] < first["CONFIG"] < first["CONTROL"]
    assert order.count("CONTROL") == 1
    control = t.regs[CONTROL.offset() + 0x3C]
    assert control == 0x0000000A  # start | cache_clear, as the vendor DDK sends


def regions_bytes(driver, log, static_ends):
    """Bytes written into each region's static part, from the HAL's write log."""
    out = {k: 0 for k in static_ends}
    for addr, n in log:
        for name, end in static_ends.items():
            r = driver.regions[name]
            lo, hi = r.addr, r.addr + end
            out[name] += max(0, min(hi, addr + n) - max(lo, addr))
    return out


def test_static_scene_is_uploaded_once():
    hal = open_hal("inproc://")
    d = Driver(hal, 64, 48)
    d.camera = camera(64, 48)
    d.set_material(1, Material((1, 0, 0), (1, 0, 0)))
    d.set_material(2, Material((0, 1, 0), (0, 1, 0)))
    rng = np.random.default_rng(3)
    room = TriangleSet(rng.uniform(-3, 3, size=(200, 3, 3)).astype(np.float32) - [0, 0, 3],
                       material=np.ones(200, np.uint32))
    d.set_static(room)
    s = d._static
    static_ends = {"node": 8 * len(s.tree.nodes), "list": 4 * (s.list_start + len(s.tree.lists)),
                   "primitive": 32 * len(s.prims), "primitive_info": 64 * len(s.infos)}
    log = []
    hal.mem_write_observers.append(lambda a, n: log.append((a, n)))
    images = []
    for frame in range(10):
        block = quad(z=1.0, size=0.3, offset=(0.1 * frame - 0.5, 0.0))
        block.material[:] = 2
        log.clear()
        images.append(d.render(block))
        written = regions_bytes(d, log, static_ends)
        if frame > 0:
            assert written == {k: 0 for k in static_ends}, (frame, written)
        assert sum(n for _, n in log) > 0   # the dynamic block is written every frame
    # the moving block is visible and moves right
    cols = [np.flatnonzero((img[:, :, 1] > 200).any(axis=0)) for img in images]
    assert all(len(c) for c in cols)
    assert cols[-1].mean() > cols[0].mean() + 10


def test_region_growth_keeps_resident_data():
    hal = open_hal("inproc://")
    d = Driver(hal, 32, 32)
    d.camera = camera(32, 32)
    d.set_static(quad())
    node_addr = d.regions["primitive"].addr
    before = d.render()
    small = np.random.default_rng(0).uniform(-0.01, 0.01, (3000, 3, 3)).astype(np.float32)
    big = TriangleSet(small + [5, 5, 0])
    d.render(big)                     # forces the primitive region to grow and move
    assert d.regions["primitive"].addr != node_addr
    after = d.render()
    np.testing.assert_array_equal(before, after)


@pytest.mark.parametrize("w,h", [(13, 7), (1, 1), (37, 21)])
def test_odd_sizes_are_padded_and_cropped(w, h):
    d = Driver(open_hal("inproc://"), w, h)
    d.camera = camera(w, h)
    d.options.background = (0.5, 0.25, 1.0)
    d.set_static(quad(z=-100.0, size=1.0, offset=(500.0, 0.0)))   # outside the view
    img = d.render()
    assert img.shape == (h, w, 3)
    # 6.13: byte = floor(c * 256), c >= 1 -> 0.99999
    assert (img == np.array([128, 64, 255], np.uint8)).all()

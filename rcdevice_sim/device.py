"""The device: register file, device memory and the frame started by CONTROL.

Models the handshake of HARDWARE.md section 3: a host write covering CONTROL+0x3C with the
start bit set latches the registers, clears end, renders the frame from what memory and
registers say into framebuffer_0, then sets end, the interrupt status bits thread_end and
fb_write_done, REPORT (tick_count, ray counts) and the SIMX counters. The frame runs
synchronously inside the write, as the vendor emulator does, so a host that polls end sees it.
A malformed image or register set ends the frame with SIMX.error_code and end set; nothing
raises into the host and nothing outside device memory is touched.
Does not model: interrupts (the DDK never enables them), sw_reset, cache_clear, multiple
cores, the DMA engine.
"""
from __future__ import annotations

import numpy as np

from rchal.spec.records import FRAMEBUFFER_PACKING
from rchal.spec.registers import CONFIG, CONTROL, OPTION, REPORT, SIMX, VARIANTS, Block
from .memory import DEFAULT_SIZE, DeviceMemory
from .pipeline import N_COUNTERS, TILE, render_frame
from .regfile import RegisterFile
from .scene import MalformedImage, SceneDecoder, decode_lights, decode_materials

CONTROL_WORD = (CONTROL.base + CONTROL.field("start").offset) // 4
START_BIT = 1 << CONTROL.field("start").lsb
MAX_RESOLUTION = 2048
DEFAULT_WATCHDOG = 1 << 20
ERR_MEMORY, ERR_RESOLUTION, ERR_REGISTER = 1, 8, 9

TICKS_PER_NODE, TICKS_PER_TRIANGLE, TICKS_PER_PIXEL = 1, 2, 4
"""Cost model of REPORT.tick_count: one tick per node step, two per triangle test, four per
pixel for generation, shading and the write (a monotone figure, not a cycle-exact count)."""


def _f24(regs: RegisterFile, block: Block, name: str) -> float:
    return float(block.unpack(regs.block_words(block))[name])


class Device:
    """A RayCore 1000 device model (``DeviceModel`` of ``rchal.transport``)."""

    def __init__(self, memory_bytes: int = DEFAULT_SIZE, precision: str = "f24") -> None:
        self.regs = RegisterFile()
        self.mem = DeviceMemory(memory_bytes)
        self.decoder = SceneDecoder(self.mem)
        self.frames = 0
        if precision not in VARIANTS:
            raise ValueError(f"precision {precision!r}: expected one of {', '.join(VARIANTS)}")
        self.regs.set(SIMX, "variant", VARIANTS.index(precision))

    # DeviceModel
    def reg_read(self, addr: int, count: int) -> np.ndarray:
        return self.regs.read(addr, count)

    def reg_write(self, addr: int, words: np.ndarray) -> None:
        words = np.asarray(words, dtype=np.uint32).reshape(-1)
        if not self.regs.write(addr, words):
            self._error(ERR_REGISTER, addr)
            return
        first = addr // 4
        if first <= CONTROL_WORD < first + words.size and words[CONTROL_WORD - first] & START_BIT:
            self.run_frame()

    def mem_read(self, addr: int, nbytes: int) -> np.ndarray:
        out = self.mem.read(addr, nbytes)
        if self.mem.take_bad_access() is not None:
            self._error(ERR_MEMORY, addr)
        return out

    def mem_write(self, addr: int, data: np.ndarray) -> None:
        if not self.mem.write(addr, data):
            self.mem.take_bad_access()
            self._error(ERR_MEMORY, addr)

    def mem_size(self) -> int:
        return self.mem.size

    # the frame
    def _error(self, code: int, address: int) -> None:
        if self.regs.get(SIMX, "error_code") == 0:
            self.regs.set(SIMX, "error_code", code)
            self.regs.set(SIMX, "error_address", address & 0xFFFFFFFF)

    def run_frame(self) -> None:
        """Render one frame from the latched registers; always ends with END set."""
        regs = self.regs
        regs.set(CONTROL, "end", 0)
        counters = np.zeros(N_COUNTERS, dtype=np.int64)
        try:
            counters = self._render()
        except MalformedImage as e:
            self._error(e.code, e.address)
        self.frames += 1
        ticks = int(counters[0]) * TICKS_PER_NODE + int(counters[1]) * TICKS_PER_TRIANGLE \
            + int(counters[2]) * TICKS_PER_PIXEL
        regs.set(REPORT, "tick_count", min(ticks, 0xFFFFFFFF))
        regs.set(REPORT, "frame_write_address", regs.get(CONFIG, "framebuffer_0"))
        regs.set(REPORT, "ray_count_0", min(int(counters[2]), 0xFFFFFFFF))
        regs.set(SIMX, "node_visits", min(int(counters[0]), 0xFFFFFFFF))
        regs.set(SIMX, "triangle_tests", min(int(counters[1]), 0xFFFFFFFF))
        regs.set(SIMX, "frame_count", self.frames & 0xFFFFFFFF)
        regs.set(CONTROL, "thread_end", 1)
        regs.set(CONTROL, "fb_write_done", 1)
        regs.set(CONTROL, "end", 1)

    def _render(self) -> np.ndarray:
        regs = self.regs
        ctl = CONTROL.unpack(regs.block_words(CONTROL))
        opt = OPTION.unpack(regs.block_words(OPTION))
        w, h, stride = int(ctl["width"]), int(ctl["height"]), int(ctl["fb_stride"])
        if not (0 < w <= MAX_RESOLUTION and 0 < h <= MAX_RESOLUTION and stride >= w):
            raise MalformedImage(ERR_RESOLUTION, CONTROL.offset(),
                                 f"resolution {w}x{h} stride {stride}")
        fb_addr = int(regs.get(CONFIG, "framebuffer_0"))
        fb_bytes = 4 * (stride * (h - 1) + w)
        if fb_addr % 4 or not self.mem.in_range(fb_addr, fb_bytes):
            raise MalformedImage(ERR_MEMORY, fb_addr, "framebuffer outside device memory")
        scene = self.decoder.decode(regs)
        n_lights = max(1, min(8, int(opt["light_number"])))
        materials, _texwords = decode_materials(regs)
        lights = decode_lights(regs, n_lights)
        cam = np.array([opt[k] for k in (
            "eye_x", "eye_y", "eye_z", "basis0_x", "basis0_y", "basis0_z",
            "basis1_x", "basis1_y", "basis1_z", "basis2_x", "basis2_y", "basis2_z", "distance")]
            + [ctl["pixel_size_x"], ctl["pixel_size_y"], ctl["start_x"], ctl["start_y"]],
            dtype=np.float32)
        background = np.array([ctl["background_r"], ctl["background_g"], ctl["background_b"]],
                              dtype=np.float32)
        shifts = np.array(FRAMEBUFFER_PACKING[int(opt["rgba_mode"])], dtype=np.uint32)
        watchdog = int(regs.get(SIMX, "watchdog")) or DEFAULT_WATCHDOG
        tiles = ((w + TILE - 1) // TILE) * ((h + TILE - 1) // TILE)
        tile_counters = np.zeros((tiles, N_COUNTERS), dtype=np.int64)
        fb = self.mem.words[fb_addr // 4: fb_addr // 4 + fb_bytes // 4]
        render_frame(w, h, cam, background, scene.groups, scene.node_split, scene.node_index,
                     scene.node_axis, scene.lists, scene.tri, scene.tri_axis, scene.tri_mat,
                     scene.info_n, materials, lights, watchdog, fb, stride, shifts, tile_counters)
        self.mem.generation[fb_addr >> 16:((fb_addr + fb_bytes - 1) >> 16) + 1] += 1
        err = int(tile_counters[:, 3].max())
        if err:
            self._error(err, 0)
        totals = tile_counters.sum(axis=0)
        return totals

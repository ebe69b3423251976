"""The device: register file, device memory and the frame started by CONTROL.

Models the handshake of HARDWARE.md section 3: a host write covering CONTROL+0x3C with the
start bit set latches the registers, clears end, renders the frame from what memory and
registers say into framebuffer_0, then sets end, the interrupt status bits thread_end and
fb_write_done, REPORT (tick_count, ray_count[6]) and the SIMX counters. The frame runs
synchronously inside the write, as the vendor emulator does, so a host that polls end sees it.
A malformed image or register set ends the frame with SIMX.error_code (the first error
since the host last cleared it) and end set; nothing raises into the host and nothing
outside device memory is touched.
Precision (DESIGN 6, docs/precision.md): SIMX.variant 0 f24 (the f24 records' values,
float32 arithmetic), 1 f64 (float64 arithmetic on the f32 extension records), 2 f24x (the
f24 values, every operation rounded to f24, run on float64 so that products and sums are
exact before the rounding) and 3 f32 (float32 arithmetic on the f32 extension records) run
one source of kernels, compiled per float type and per type of the f24x switch. f32 and f64
read the values of the frame from the f32 records when SIMX.f32_enable is 1 (rcdevice_sim/
f32records.py), else from the f24 ones; any other code ends the frame with error 9 (bad
register value) at the variant register.
Units (DESIGN 6): the frame runs only the units it uses (unitselect.py; the texture unit is
then compiled out of the kernel) and SIMX.units_used says which (bits SIMX_UNITS);
SIMX.force_full runs every unit in the kernel with the texture unit. The image is the same
either way; the counters of the units left out (shadow rays) differ.
A frame's steps (Device._render): latch and validate the registers, gather its inputs (the
scene, shading and texture tables and the frame's values, from the f24 image or the f32
records), choose the units, build the kernels' parameters (frameparams.py, one builder for
either source of values; the layouts are abi.py's), run the kernels, collect the errors and
counters (counters.py).
OPTION.super_sampling renders 2 x 2 samples per pixel and averages them (supersample.py);
adaptive rendering is not modelled (every pixel is rendered).
Several boards (HARDWARE.md 8): a card renders the band CONTROL.resolution.height high into
framebuffer_0 from row 0; SIMX.first_row (this model's extension) says which row of the full
frame its row 0 is, so its primary rays are the full frame's bit for bit (0: rays from
CONTROL.start.y as the vendor's per-card start.y says). SIMX.clock_mhz is the clock the
model stands for; given a clock or a thread count it paces its frames and reports their
measured time as tick_count (boardclock.py), else the deterministic cost model.
Does not model: interrupts (the DDK never enables them), sw_reset, cache_clear, multiple
cores, the DMA engine.
"""
from __future__ import annotations

import dataclasses
import time

import numpy as np

from rchal.spec.registers import (AST, CONFIG, CONTROL, ERR_MEMORY, ERR_REGISTER, ERR_RESOLUTION,
                                  ERR_SATURATED, OPTION, REPORT, SIMX, UNIT_TEXTURE, VARIANTS)
from .boardclock import BoardTiming, kernel_threads
from .abi import ALL_UNITS, C_ERR, C_ERR_ADDR, C_NAN, IP_SHIFTS, L_TYPE, N_COUNTERS, SH
from .counters import U32_MAX, saturate, write_counters
from .f32records import F32Decoder
from .frameparams import frame_params, register_values
from .memory import DEFAULT_SIZE, DeviceMemory
from .pipeline import TILE, render_frame
from .regfile import RegisterFile
from . import supersample
from .scene import MalformedImage, SceneArrays, SceneDecoder, decode_lights, decode_materials
from .texcache import TextureCache
from .unitselect import UnitSelector
from .units.f24x import FX_ON

CONTROL_WORD = (CONTROL.base + CONTROL.field("start").offset) // 4
START_BIT = 1 << CONTROL.field("start").lsb
MAX_RESOLUTION = 2048
VARIANT_MODES = {0: (np.float32, None, False),     # f24
                 1: (np.float64, None, True),      # f64
                 2: (np.float64, FX_ON, False),    # f24x
                 3: (np.float32, None, True)}      # f32
"""SIMX.variant -> (float type of the kernels, f24x switch, reads the f32 records)."""


@dataclasses.dataclass
class Latched:
    """The registers of a frame that say how to run it, validated."""

    ft: type                 # float type of the kernels
    fx: int | None           # the f24x switch (units/f24x)
    reads_f32: bool          # the variant reads the f32 records when SIMX.f32_enable is 1
    ctl: dict
    opt: dict
    width: int
    height: int
    stride: int              # framebuffer row stride in words
    fb_addr: int
    fb_bytes: int


@dataclasses.dataclass
class FrameInputs:
    """What the kernels read in one frame: the scene, the shading tables and the values."""

    scene: SceneArrays
    materials: np.ndarray
    lights: np.ndarray
    transmit: np.ndarray
    tex_table: np.ndarray
    tex_data: np.ndarray
    values: dict             # the frame's values by FRAME_F32 name (frameparams)
    f32_records: bool        # the values come from the f32 records


class Device:
    """A RayCore 1000 device model (``DeviceModel`` of ``rchal.transport``)."""

    def __init__(self, memory_bytes: int = DEFAULT_SIZE, precision: str = "f24",
                 clock_mhz: int | None = None, threads: int | None = None) -> None:
        self.regs = RegisterFile()
        self.mem = DeviceMemory(memory_bytes)
        self.decoder = SceneDecoder(self.mem)
        self.f32 = F32Decoder(self.mem)
        self._f32_scene: tuple | None = None
        self.unit_selector = UnitSelector()
        self.textures = TextureCache(self.mem)
        self.frames = 0
        if precision not in VARIANTS:
            raise ValueError(f"precision {precision!r}: expected one of {', '.join(VARIANTS)}")
        self.regs.set(SIMX, "variant", VARIANTS.index(precision))
        self.timing = BoardTiming(clock_mhz, threads)
        self.regs.set(SIMX, "clock_mhz", self.timing.clock_mhz)

    @property
    def clock_mhz(self) -> int:
        """The clock this model stands for (SIMX.clock_mhz; a link server announces it in INFO)."""
        return self.timing.clock_mhz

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
            self.regs.set(SIMX, "error_address", int(address) & U32_MAX)

    def run_frame(self) -> None:
        """Render one frame from the latched registers; always ends with END set."""
        regs = self.regs
        regs.set(CONTROL, "end", 0)
        counters = np.zeros(N_COUNTERS, dtype=np.int64)
        started = time.perf_counter()
        try:
            with kernel_threads(self.timing.threads):
                counters = self._render()
        except MalformedImage as e:
            self._error(e.code, e.address)
        self.frames += 1
        write_counters(regs, counters)
        if self.timing.timed:
            regs.set(REPORT, "tick_count", saturate(self.timing.ticks(self.timing.pace(started))))
        regs.set(REPORT, "frame_write_address", regs.get(CONFIG, "framebuffer_0"))
        regs.set(SIMX, "frame_count", self.frames & U32_MAX)
        regs.set(CONTROL, "thread_end", 1)
        regs.set(CONTROL, "fb_write_done", 1)
        regs.set(CONTROL, "end", 1)

    def _render(self) -> np.ndarray:
        """The frame's steps; returns the counters summed over the tiles."""
        frame = self._latch()
        inputs = self._inputs(frame)
        units = ALL_UNITS if self.regs.get(SIMX, "force_full") else self.unit_selector.units(
            inputs.scene.groups, inputs.scene.used_materials, inputs.materials, inputs.lights,
            inputs.tex_table, inputs.tex_data, frame.opt)
        self.regs.set(SIMX, "units_used", units)
        tile_counters = self._run(frame, inputs, units)
        return self._collect(frame, tile_counters)

    def _latch(self) -> Latched:
        """The variant, the frame's geometry and its framebuffer, checked (MalformedImage)."""
        regs = self.regs
        variant = int(regs.get(SIMX, "variant"))
        if variant not in VARIANT_MODES:
            raise MalformedImage(ERR_REGISTER, SIMX.addr("variant"),
                                 f"variant {variant}: implemented are "
                                 + ", ".join(f"{k} {VARIANTS[k]}" for k in VARIANT_MODES))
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
        return Latched(*VARIANT_MODES[variant], ctl, opt, w, h, stride, fb_addr, fb_bytes)

    def _inputs(self, frame: Latched) -> FrameInputs:
        """The scene, materials, lights, textures and values of the frame: decoded from the
        f24 image and registers, then, for a variant that reads them, from the f32 records."""
        regs = self.regs
        scene = self.decoder.decode(regs)
        n_lights = max(1, min(8, int(frame.opt["light_number"])))
        materials, texwords = decode_materials(regs)
        lights = decode_lights(regs, n_lights)
        tex_table, tex_data = self.textures.frame_tables(texwords, scene.used_materials,
                                                         int(regs.get(CONFIG, "texture")))
        values = register_values(frame.ctl, frame.opt, AST.unpack(regs.block_words(AST)))
        inputs = FrameInputs(scene, materials, lights, scene.transmit, tex_table, tex_data,
                             values, False)
        if frame.reads_f32 and regs.get(SIMX, "f32_enable"):
            n_prim = scene.tri.shape[0]
            vals = self.f32.decode(regs, n_prim, np.unique(scene.lists[scene.lists < n_prim]))
            lights[:, :L_TYPE] = vals.lights[:n_lights]
            inputs = FrameInputs(self._with_f32(scene, vals), vals.materials, lights, vals.transmit,
                                 tex_table, tex_data, vals.frame, True)
        return inputs

    def _run(self, frame: Latched, inputs: FrameInputs, units: int) -> np.ndarray:
        """Run the kernels into the framebuffer (through the sample grid with super sampling);
        returns the counters of every tile."""
        ft, w, h = frame.ft, frame.width, frame.height
        ss = bool(frame.opt["super_sampling"])
        if ss:
            grid = (supersample.FACTOR * w, supersample.FACTOR * h, supersample.FACTOR * w)
            target = np.zeros(grid[0] * grid[1], dtype=np.uint32)
        else:
            grid = (w, h, frame.stride)
            target = self.mem.words[frame.fb_addr // 4:(frame.fb_addr + frame.fb_bytes) // 4]
        row0 = int(self.regs.get(SIMX, "first_row")) * (supersample.FACTOR if ss else 1)
        cam, fp, ip = frame_params(ft, inputs.values, frame.opt, inputs.f32_records, grid, units,
                                   int(self.regs.get(SIMX, "watchdog")), row0)
        if ss:
            cam = supersample.sample_camera(cam)
        shade = SH.tuple_of(MATERIALS=inputs.materials.astype(ft), LIGHTS=inputs.lights.astype(ft),
                            TRANSMIT=inputs.transmit.astype(ft), TEX_TABLE=inputs.tex_table,
                            TEX_DATA=inputs.tex_data)
        tiles = ((grid[0] + TILE - 1) // TILE) * ((grid[1] + TILE - 1) // TILE)
        tile_counters = np.zeros((tiles, N_COUNTERS), dtype=np.int64)
        render_frame(cam, fp, ip, inputs.scene.kernel_tuple(ft), shade, target, tile_counters,
                     frame.fx, 1 if units & UNIT_TEXTURE else None)
        if ss:
            fb = np.lib.stride_tricks.as_strided(
                self.mem.words[frame.fb_addr // 4:], shape=(h, w), strides=(4 * frame.stride, 4),
                writeable=True)
            fb[:] = supersample.box_average(target, w, h, ip[IP_SHIFTS:IP_SHIFTS + 3])
        return tile_counters

    def _collect(self, frame: Latched, tile_counters: np.ndarray) -> np.ndarray:
        """Mark the framebuffer written, report the first error of the frame and a non-finite
        colour; the counters summed over the tiles."""
        fb_addr, fb_bytes = frame.fb_addr, frame.fb_bytes
        self.mem.generation[fb_addr >> 16:((fb_addr + fb_bytes - 1) >> 16) + 1] += 1
        errs = np.flatnonzero(tile_counters[:, C_ERR])
        if errs.size:
            where = int(tile_counters[errs[0], C_ERR_ADDR])
            ss = bool(frame.opt["super_sampling"])
            self._error(int(tile_counters[errs[0], C_ERR]),
                        supersample.sample_index_to_pixel(where, frame.width) if ss else where)
        totals = tile_counters.sum(axis=0)
        if totals[C_NAN]:
            self._error(ERR_SATURATED, 0)
        return totals

    def _with_f32(self, scene, vals):
        """The frame's scene arrays with the f32 records' values (cached while both last)."""
        key = (id(scene), id(vals.tri), id(vals.info_n), id(vals.info_uv), id(vals.transmit),
               vals.groups.tobytes())
        if self._f32_scene is not None and self._f32_scene[0] == key:
            return self._f32_scene[1]
        out = dataclasses.replace(scene, groups=vals.groups.astype(np.float32), tri=vals.tri,
                                  info_n=vals.info_n, info_uv=vals.info_uv, info_lod=vals.info_lod,
                                  transmit=vals.transmit, _typed={})
        self._f32_scene = (key, out, scene, vals)   # keeps the keyed objects alive
        return out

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
Units (DESIGN 6): the frame runs only the units it uses -- the top level when there are
several trees, the texture unit when a used material enables a texture (the kernel is then
compiled with it; without, it is compiled out), shadow rays when OPTION.shadow is on and
some light and some used material have a diffuse or specular term, secondary rays when
ray_bounce > 0 and a used material reflects or transmits or a used texture has a
transparent (alpha 0) texel -- and SIMX.units_used says which (bits SIMX_UNITS);
SIMX.force_full runs every unit in the kernel with the texture unit. The image is the same
either way; the counters of the units left out (shadow rays) differ.
OPTION.super_sampling renders 2 x 2 samples per pixel and averages them (supersample.py);
adaptive rendering is not modelled (every pixel is rendered).
Does not model: interrupts (the DDK never enables them), sw_reset, cache_clear, multiple
cores, the DMA engine.
"""
from __future__ import annotations

import numpy as np

import dataclasses

from rchal.spec.records import FRAMEBUFFER_PACKING
from rchal.spec.registers import (AST, CONFIG, CONTROL, OPTION, REPORT, SIMX, UNIT_SECONDARY,
                                  UNIT_SHADOW, UNIT_TEXTURE, UNIT_TOP_LEVEL, VARIANTS, Block)
from .f32records import F32Decoder
from .memory import DEFAULT_SIZE, DeviceMemory
from .pipeline import (C_ERR, C_ERR_ADDR, C_NAN, C_NODES, C_PIXELS, C_RAY, C_TEXELS, C_TRIS,
                       FP_BARY_ERR, FP_BG, FP_CA_END, FP_CA_START, FP_CA_W, FP_OFFSET, FP_THRESHOLD,
                       FP_TMIN, IP_BOUNCE,
                       IP_CAM_ATTEN, IP_COLOR_SHADOW, IP_H, IP_LOD, IP_NORMAL_MAP, IP_SHADOW,
                       IP_SHIFTS, IP_STRIDE, IP_W, IP_WATCHDOG, N_COUNTERS, N_FP, N_IP, TILE,
                       IP_UNITS, ALL_UNITS, render_frame)
from .regfile import RegisterFile
from . import supersample
from .scene import MalformedImage, SceneDecoder, decode_lights, decode_materials
from .texcache import TextureCache
from .units.f24x import FX_ON
from .units.secondary import OFFSET_REL, OFFSET_REL_F32
from .units.traversal import BARY_ERR_F24, BARY_ERR_F32
from .units.shading import L_DIFF, L_SPEC, M_DIFF, M_LEVEL, M_REFL, M_SPEC, M_TRANS
from .units.texture import SLOT_DIFFUSE, TT_ENABLE

CONTROL_WORD = (CONTROL.base + CONTROL.field("start").offset) // 4
START_BIT = 1 << CONTROL.field("start").lsb
MAX_RESOLUTION = 2048
DEFAULT_WATCHDOG = 1 << 20
T_MIN_EMULATOR = 2.0 ** -26
ERR_MEMORY, ERR_RESOLUTION, ERR_REGISTER, ERR_SATURATED = 1, 8, 9, 10
U32_MAX = 0xFFFFFFFF
VARIANT_MODES = {0: (np.float32, None, False),     # f24
                 1: (np.float64, None, True),      # f64
                 2: (np.float64, FX_ON, False),    # f24x
                 3: (np.float32, None, True)}      # f32
"""SIMX.variant -> (float type of the kernels, f24x switch, reads the f32 records)."""

TICKS_PER_PIXEL, TICKS_PER_RAY, TICKS_PER_NODE, TICKS_PER_TRIANGLE, TICKS_PER_TEXEL = 4, 8, 1, 2, 1
"""Cost model of REPORT.tick_count (a monotone figure, not a cycle-exact count): 4 ticks per
pixel (generation and write), 8 per ray of any kind (setup, hit point, shading of its hit),
1 per kd-node step, 2 per triangle test, 1 per texel read."""


def _sat(v: int) -> int:
    """Counters saturate at 2^32 - 1; they never wrap."""
    return int(min(max(int(v), 0), U32_MAX))


class Device:
    """A RayCore 1000 device model (``DeviceModel`` of ``rchal.transport``)."""

    def __init__(self, memory_bytes: int = DEFAULT_SIZE, precision: str = "f24") -> None:
        self.regs = RegisterFile()
        self.mem = DeviceMemory(memory_bytes)
        self.decoder = SceneDecoder(self.mem)
        self.f32 = F32Decoder(self.mem)
        self._f32_scene: tuple | None = None
        self._alpha0: tuple | None = None
        self.textures = TextureCache(self.mem)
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
            self.regs.set(SIMX, "error_address", int(address) & U32_MAX)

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
        rays = counters[C_RAY:C_RAY + 6]
        ticks = (int(counters[C_PIXELS]) * TICKS_PER_PIXEL + int(rays.sum()) * TICKS_PER_RAY
                 + int(counters[C_NODES]) * TICKS_PER_NODE + int(counters[C_TRIS]) * TICKS_PER_TRIANGLE
                 + int(counters[C_TEXELS]) * TICKS_PER_TEXEL)
        regs.set(REPORT, "tick_count", _sat(ticks))
        regs.set(REPORT, "frame_write_address", regs.get(CONFIG, "framebuffer_0"))
        for k in range(6):
            regs.set(REPORT, f"ray_count_{k}", _sat(rays[k]))
        regs.set(SIMX, "node_visits", _sat(counters[C_NODES]))
        regs.set(SIMX, "triangle_tests", _sat(counters[C_TRIS]))
        regs.set(SIMX, "texel_fetches", _sat(counters[C_TEXELS]))
        regs.set(SIMX, "shadow_rays", _sat(rays[1] + rays[4]))
        regs.set(SIMX, "secondary_rays", _sat(rays[2] + rays[3] + rays[5]))
        regs.set(SIMX, "frame_count", self.frames & U32_MAX)
        regs.set(CONTROL, "thread_end", 1)
        regs.set(CONTROL, "fb_write_done", 1)
        regs.set(CONTROL, "end", 1)

    def _render(self) -> np.ndarray:
        regs = self.regs
        variant = int(regs.get(SIMX, "variant"))
        if variant not in VARIANT_MODES:
            raise MalformedImage(ERR_REGISTER, SIMX.addr("variant"),
                                 f"variant {variant}: implemented are "
                                 + ", ".join(f"{k} {VARIANTS[k]}" for k in VARIANT_MODES))
        ft, fx, reads_f32 = VARIANT_MODES[variant]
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
        materials, texwords = decode_materials(regs)
        lights = decode_lights(regs, n_lights)
        tex_table, tex_data = self.textures.frame_tables(texwords, scene.used_materials,
                                                         int(regs.get(CONFIG, "texture")))
        cam = np.array([opt[k] for k in (
            "eye_x", "eye_y", "eye_z", "basis0_x", "basis0_y", "basis0_z",
            "basis1_x", "basis1_y", "basis1_z", "basis2_x", "basis2_y", "basis2_z", "distance")]
            + [ctl["pixel_size_x"], ctl["pixel_size_y"], ctl["start_x"], ctl["start_y"]], dtype=ft)
        fp = np.zeros(N_FP, dtype=ft)
        fp[FP_BG:FP_BG + 3] = [ctl["background_r"], ctl["background_g"], ctl["background_b"]]
        fp[FP_THRESHOLD] = opt["threshold_weight"]
        min_dist = float(AST.unpack(regs.block_words(AST))["min_dist"])
        fp[FP_TMIN] = min_dist if min_dist > 0 else T_MIN_EMULATOR
        fp[FP_CA_START], fp[FP_CA_END] = opt["camera_atten_start"], opt["camera_atten_end"]
        fp[FP_CA_W:FP_CA_W + 3] = [opt["camera_atten_w0"], opt["camera_atten_w1"], opt["camera_atten_w2"]]
        transmit = scene.transmit
        fp[FP_OFFSET], fp[FP_BARY_ERR] = OFFSET_REL, BARY_ERR_F24
        if reads_f32 and regs.get(SIMX, "f32_enable"):
            fp[FP_OFFSET], fp[FP_BARY_ERR] = OFFSET_REL_F32, BARY_ERR_F32
            n_prim = scene.tri.shape[0]
            vals = self.f32.decode(regs, n_prim, np.unique(scene.lists[scene.lists < n_prim]))
            scene = self._with_f32(scene, vals)
            materials = vals.materials
            lights[:, :23] = vals.lights[:n_lights]
            transmit = vals.transmit
            fr = vals.frame
            cam = vals.camera.astype(ft)
            fp[FP_BG:FP_BG + 3] = [fr["background_r"], fr["background_g"], fr["background_b"]]
            fp[FP_THRESHOLD] = fr["threshold_weight"]
            fp[FP_TMIN] = fr["min_dist"] if fr["min_dist"] > 0 else T_MIN_EMULATOR
            fp[FP_CA_START], fp[FP_CA_END] = fr["camera_atten_start"], fr["camera_atten_end"]
            fp[FP_CA_W:FP_CA_W + 3] = [fr["camera_atten_w0"], fr["camera_atten_w1"], fr["camera_atten_w2"]]
        units = ALL_UNITS if regs.get(SIMX, "force_full") else self._units(
            scene, materials, lights, tex_table, tex_data, opt)
        regs.set(SIMX, "units_used", units)
        # super sampling (supersample.py): the frame of the sample grid into scratch words
        ss = bool(opt["super_sampling"])
        if ss:
            cam = supersample.sample_camera(cam)
            rw, rh = supersample.FACTOR * w, supersample.FACTOR * h
            rstride = rw
            target = np.zeros(rw * rh, dtype=np.uint32)
        else:
            rw, rh, rstride = w, h, stride
            target = self.mem.words[fb_addr // 4: fb_addr // 4 + fb_bytes // 4]
        ip = np.zeros(N_IP, dtype=np.int64)
        ip[IP_UNITS] = units
        ip[IP_W], ip[IP_H], ip[IP_STRIDE] = rw, rh, rstride
        ip[IP_SHADOW], ip[IP_COLOR_SHADOW] = opt["shadow"], opt["color_shadow"]
        ip[IP_LOD], ip[IP_NORMAL_MAP] = opt["lod"], opt["normal_map"]
        ip[IP_BOUNCE], ip[IP_CAM_ATTEN] = opt["ray_bounce"], opt["camera_atten"]
        ip[IP_WATCHDOG] = int(regs.get(SIMX, "watchdog")) or DEFAULT_WATCHDOG
        ip[IP_SHIFTS:IP_SHIFTS + 3] = FRAMEBUFFER_PACKING[int(opt["rgba_mode"])][:3]
        shade = (materials.astype(ft), lights.astype(ft), transmit.astype(ft), tex_table, tex_data)
        tiles = ((rw + TILE - 1) // TILE) * ((rh + TILE - 1) // TILE)
        tile_counters = np.zeros((tiles, N_COUNTERS), dtype=np.int64)
        render_frame(cam, fp, ip, scene.kernel_tuple(ft), shade, target, tile_counters, fx,
                     1 if units & UNIT_TEXTURE else None)
        if ss:
            fb = np.lib.stride_tricks.as_strided(
                self.mem.words[fb_addr // 4:], shape=(h, w), strides=(4 * stride, 4), writeable=True)
            fb[:] = supersample.box_average(target, w, h, ip[IP_SHIFTS:IP_SHIFTS + 3])
        self.mem.generation[fb_addr >> 16:((fb_addr + fb_bytes - 1) >> 16) + 1] += 1
        errs = np.flatnonzero(tile_counters[:, C_ERR])
        if errs.size:
            where = int(tile_counters[errs[0], C_ERR_ADDR])
            self._error(int(tile_counters[errs[0], C_ERR]),
                        supersample.sample_index_to_pixel(where, w) if ss else where)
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

    def _units(self, scene, materials, lights, tex_table, tex_data, opt) -> int:
        """The SIMX_UNITS bits of the units the frame uses."""
        used = scene.used_materials
        mats = materials[used]
        top = scene.groups.shape[0] > 1
        texture = bool(used.size) and bool(tex_table[used, :, TT_ENABLE].any())
        lit = bool((lights[:, L_DIFF:L_DIFF + 3] != 0).any() or (lights[:, L_SPEC:L_SPEC + 3] != 0).any())
        shaded = texture or bool((mats[:, M_DIFF:M_DIFF + 3] != 0).any()) or bool(
            ((mats[:, M_LEVEL] > 0)[:, None] & (mats[:, M_SPEC:M_SPEC + 3] != 0)).any())
        shadow = bool(opt["shadow"]) and lit and shaded
        secondary = int(opt["ray_bounce"]) > 0 and (
            bool((mats[:, M_REFL] != 0).any() or (mats[:, M_TRANS] != 0).any())
            or (bool(used.size) and bool(tex_table[used, SLOT_DIFFUSE, TT_ENABLE].any())
                and self._has_alpha0(tex_data)))
        return (UNIT_TOP_LEVEL * top | UNIT_TEXTURE * texture | UNIT_SHADOW * shadow
                | UNIT_SECONDARY * secondary)

    def _has_alpha0(self, tex_data) -> bool:
        """Whether the frame's texel atlas holds a transparent texel (a pass-through ray)."""
        if self._alpha0 is None or self._alpha0[0] is not tex_data:
            self._alpha0 = (tex_data, bool((tex_data[:, 3] == 0).any()))
        return self._alpha0[1]

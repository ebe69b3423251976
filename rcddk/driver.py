"""The driver kit's frame: scene into device memory and registers, START, wait, read back.

The order of the handshake follows HARDWARE.md section 3: geometry buffers, camera
(OPTION), lights, AST, CONTROL pixel geometry, CONFIG, transmit / primitive buffers, then the
register blocks with CONTROL last, which starts the frame; the driver polls CONTROL.end with
a timeout and reads framebuffer_0 back. Static geometry is encoded and uploaded once; the
dynamic part every frame, placed after it (HARDWARE.md 4.7).

Precision variants (DESIGN.md 6, docs/precision.md): ``set_precision`` writes SIMX.variant on
the device model. For the f32 and f64 variants the driver also writes the f32 extension
records (float32 triangles, primitive infos, group boxes and the frame / light / material
state block, rchal.spec.records ``*_F32``) next to the f24 ones and points SIMX at them; it
keeps the triangles of the static scene, so a switch of variant re-sends what the new variant
reads without the application uploading its scene again. A real board (SIMX.id absent) only
ever gets f24 records and only the f24 variant.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from rchal.hal import Hal
from rchal.provenance import labelled
from rchal.spec.records import (F32_STATE_BYTES, FRAMEBUFFER_PACKING, GROUP_BOX, MATERIAL_COUNT,
                                PRIMITIVE_INFO_F32, TRIANGLE_F32)
from rchal.spec.registers import AST, CONFIG, CONTROL, LIGHT, MATERIAL, OPTION, REPORT, SIMX, \
    SIMX_ERRORS, SIMX_ID, VARIANTS
from .encode import (f24_box_words, f32_state_block, frame_values, group_records_f32, light_block,
                     material_block, option_words, pixel_geometry, primitive_info_records,
                     primitive_info_records_f32, transmit_records, triangle_records,
                     triangle_records_f32)
from .heap import DeviceHeap
from .regions import Region
from .scene import DEFAULT_LIGHT, Camera, Light, Material, Options, TriangleSet
from .kdtree import KdTree, build_kdtree

FRAME_TIMEOUT = 30.0
MAX_RESOLUTION = 2048
MIN_DIST = 0x300000  # AST.min_dist as the vendor DDK writes it (2^-15)
MIN_DIST_VALUE = 2.0 ** -15
F32_VARIANTS = ("f32", "f64")
"""Variants that read the f32 extension records."""


class DeviceError(RuntimeError):
    """The device finished a frame with an error code in the SIMX block."""


def _round_up(x: int, m: int) -> int:
    return (x + m - 1) // m * m


@dataclass
class _Encoded:
    """One tree's encoded records and where they start (absolute indices)."""

    tree: KdTree
    prims: np.ndarray
    infos: np.ndarray
    prim_start: int
    node_start: int
    list_start: int
    tris: TriangleSet | None = None
    f32: tuple[np.ndarray, np.ndarray] | None = None

    def f32_records(self) -> tuple[np.ndarray, np.ndarray]:
        """(triangle_f32, primitive_info_f32) records, encoded on first use and kept."""
        if self.f32 is None:
            self.f32 = (triangle_records_f32(self.tris), primitive_info_records_f32(self.tris))
        return self.f32


@dataclass
class FrameTimes:
    """Seconds spent in each part of the last frame."""

    build: float = 0.0
    upload: float = 0.0
    render: float = 0.0
    readback: float = 0.0


class Driver:
    """Drives one device through a HAL: a driver developer's entry point."""

    def __init__(self, hal: Hal, width: int = 800, height: int = 480,
                 precision: str | None = None) -> None:
        self.hal = hal
        self.heap = DeviceHeap(hal.mem_size())
        self.camera = Camera()
        self.options = Options()
        self.materials: dict[int, Material] = {0: Material((1, 1, 1), (1, 1, 1), (0, 0, 0))}
        self.lights: list[Light] = []
        self._static: _Encoded | None = None
        self.regions = {name: Region(name, hal, self.heap) for name in
                        ("node", "list", "primitive", "primitive_info", "transmit")}
        self.static_uploads = 0
        self.times = FrameTimes()
        self.static_build_time = 0.0
        self.is_model = self.hal.read32(SIMX.offset()) == SIMX_ID
        self._fb: tuple[int, int] | None = None
        self.set_resolution(width, height)
        self._init_registers()
        self.f32_regions: dict[str, Region] | None = None
        self._static_gen = 0
        self._f32_static_gen = -1
        self.precision = self._device_precision()
        wanted = precision or getattr(hal.transport, "precision", None)
        if wanted:
            self.set_precision(wanted)

    # precision variants (DESIGN 6)
    def _device_precision(self) -> str:
        if not self.is_model:
            return "f24"
        code = int(self.hal.read_field(SIMX, "variant"))
        return VARIANTS[code] if code < len(VARIANTS) else "f24"

    @property
    def uses_f32(self) -> bool:
        """True when the device reads the f32 extension records (model, variant f32 or f64)."""
        return self.is_model and self.precision in F32_VARIANTS

    @labelled
    def set_precision(self, name: str) -> None:
        """Select the device's precision variant: f24 (default), f24x, f32 or f64.

        On the model this writes SIMX.variant (keeping force_full) and, for f32 / f64, sends
        the f32 records of the static scene if the device does not have them yet. A real
        board only computes in its own f24 arithmetic: anything but f24 is a ValueError.
        """
        if name not in VARIANTS:
            raise ValueError(f"precision {name!r}: expected one of {', '.join(VARIANTS)}")
        if not self.is_model:
            if name != "f24":
                raise ValueError(f"precision {name!r}: the device is a real board (SIMX.id does not "
                                 f"answer), which only takes f24 records; precision variants are "
                                 f"a feature of the device model")
            self.precision = name
            return
        f = SIMX.field("variant")
        addr = SIMX.addr("variant")
        word = self.hal.read32(addr)
        self.hal.write32(addr, (word & ~f.mask) | (VARIANTS.index(name) << f.lsb))
        self.precision = name
        if self.uses_f32 and self._static is not None and self._f32_static_gen != self._static_gen:
            self._place([self._static], 0)
            self._write_f32_encoded(self._static)
            self._f32_static_gen = self._static_gen

    def set_force_full(self, on: bool) -> None:
        """SIMX.force_full (model only): the device runs its full pipeline on every frame."""
        if not self.is_model:
            raise ValueError("force_full is a device-model register (SIMX); this is a real board")
        f = SIMX.field("force_full")
        addr = SIMX.addr("force_full")
        word = self.hal.read32(addr)
        self.hal.write32(addr, (word & ~f.mask) | (int(bool(on)) << f.lsb))

    # configuration
    def set_resolution(self, width: int, height: int) -> None:
        """Render size; any 1..2048 is accepted, the device surface is padded to 8."""
        if not (1 <= width <= MAX_RESOLUTION and 1 <= height <= MAX_RESOLUTION):
            raise ValueError(f"resolution {width}x{height}: expected 1..{MAX_RESOLUTION} each")
        self.width, self.height = int(width), int(height)
        self.surface = (_round_up(self.width, 8), _round_up(self.height, 8))
        nbytes = 4 * self.surface[0] * self.surface[1]
        if self._fb is not None:
            self.heap.release(self._fb[0])
        self._fb = (self.heap.alloc(nbytes, 0x2000), nbytes)

    @labelled
    def set_material(self, name: int, material: Material) -> None:
        if not 0 <= name < MATERIAL_COUNT:
            raise ValueError(f"material name {name}: expected 0..{MATERIAL_COUNT - 1}")
        self.materials[name] = material
        self.hal.write_block(MATERIAL, material_block(material), name)

    def _init_registers(self) -> None:
        for name, m in self.materials.items():
            self.hal.write_block(MATERIAL, material_block(m), name)
        self.hal.write_block(AST, _ast_words(1, 0, np.zeros(3), np.zeros(3)))

    # static scene
    @labelled
    def set_static(self, tris: TriangleSet | None) -> None:
        """Build and upload the static tree once; None removes the static scene."""
        t0 = time.perf_counter()
        if tris is None or len(tris) == 0:
            self._static = None
            return
        tree = build_kdtree(tris.vertices, 0, 16, 0)
        self._static = _Encoded(tree, triangle_records(tris), primitive_info_records(tris), 0, 0, 16,
                                tris)
        self._static_gen += 1
        self.static_build_time = time.perf_counter() - t0
        self._upload_static()

    def _encode_dynamic(self, tris: TriangleSet) -> _Encoded:
        s = self._static
        if s is None:
            prim0, node0, list0 = 0, 0, 0
        else:
            prim0 = _round_up(s.prim_start + len(s.prims), 2)
            node0 = _round_up(s.node_start + len(s.tree.nodes), 8)
            list0 = _round_up(s.list_start + len(s.tree.lists), 16)
        tree = build_kdtree(tris.vertices, node0, list0, prim0)
        return _Encoded(tree, triangle_records(tris), primitive_info_records(tris), prim0, node0, list0,
                        tris)

    # memory
    @labelled
    def _place(self, encs: list[_Encoded], n_groups: int) -> None:
        """Make every region large enough for the records of ``encs`` (and group boxes)."""
        def end(size, key):
            return size * max((key(e) for e in encs), default=0)
        self.regions["node"].ensure(end(8, lambda e: e.node_start + len(e.tree.nodes)) or 8)
        self.regions["list"].ensure(end(4, lambda e: e.list_start + len(e.tree.lists)) or 4)
        prims = end(1, lambda e: e.prim_start + len(e.prims))
        self.regions["primitive"].ensure(32 * (prims + n_groups + 1))
        self.regions["primitive_info"].ensure(64 * (prims + n_groups + 1))
        self.regions["transmit"].ensure(8 * MATERIAL_COUNT)
        if self.uses_f32:
            if self.f32_regions is None:
                self.f32_regions = {name: Region(name, self.hal, self.heap) for name in
                                    ("primitive_f32", "primitive_info_f32", "state_f32")}
            r = self.f32_regions
            r["primitive_f32"].ensure(TRIANGLE_F32.size * (prims + n_groups + 1))
            r["primitive_info_f32"].ensure(PRIMITIVE_INFO_F32.size * (prims + n_groups + 1))
            r["state_f32"].ensure(F32_STATE_BYTES)

    @labelled
    def _write_f32_encoded(self, e: _Encoded) -> None:
        prims, infos = e.f32_records()
        self.f32_regions["primitive_f32"].write(TRIANGLE_F32.size * e.prim_start, prims)
        self.f32_regions["primitive_info_f32"].write(PRIMITIVE_INFO_F32.size * e.prim_start, infos)

    @labelled
    def _write_f32_frame(self, first: _Encoded | None, g0: int | None, s: _Encoded | None,
                         dyn: _Encoded | None) -> None:
        """The f32 state block, the group boxes' f32 slots and the SIMX pointers to them."""
        r = self.f32_regions
        if g0 is not None:
            recs = group_records_f32(np.array([s.tree.box_min, dyn.tree.box_min]),
                                     np.array([s.tree.box_max, dyn.tree.box_max]),
                                     np.array([s.node_start, dyn.node_start]))
            r["primitive_f32"].write(TRIANGLE_F32.size * g0, recs)
        lo = first.tree.box_min if first is not None else np.zeros(3)
        hi = first.tree.box_max if first is not None else np.zeros(3)
        frame = frame_values(self.camera, self.options, self.width, self.height, lo, hi,
                             MIN_DIST_VALUE)
        r["state_f32"].write(0, f32_state_block(frame, self.lights or [DEFAULT_LIGHT], self.materials))
        names = ("f32_enable", "f32_primitive", "f32_primitive_info", "f32_state")
        assert [SIMX.field(n).word for n in names] == list(range(SIMX.field(names[0]).word,
                                                                 SIMX.field(names[0]).word + 4))
        self.hal.write_words(SIMX.addr(names[0]), np.array(
            [1, r["primitive_f32"].addr, r["primitive_info_f32"].addr, r["state_f32"].addr],
            dtype=np.uint32))

    @labelled
    def _write_encoded(self, e: _Encoded) -> None:
        r = self.regions
        r["node"].write(8 * e.node_start, e.tree.nodes)
        r["list"].write(4 * e.list_start, e.tree.lists)
        r["primitive"].write(32 * e.prim_start, e.prims)
        r["primitive_info"].write(64 * e.prim_start, e.infos)

    def _upload_static(self) -> None:
        t0 = time.perf_counter()
        self._place([self._static], 0)
        self._write_encoded(self._static)
        if self.uses_f32:
            self._write_f32_encoded(self._static)
            self._f32_static_gen = self._static_gen
        self.static_uploads += 1

    # the frame
    @labelled
    def render(self, dynamic: TriangleSet | None = None, timeout: float = FRAME_TIMEOUT) -> np.ndarray:
        """Render one frame; returns (height, width, 3) uint8, row 0 at the top."""
        times = FrameTimes()
        t0 = time.perf_counter()
        dyn = self._encode_dynamic(dynamic) if dynamic is not None and len(dynamic) else None
        s = self._static
        groups = None
        if s is not None and dyn is not None:
            e = dyn.prim_start + len(dyn.prims)
            g0 = e if e % 2 == 0 else e + 1
            groups = (g0, _group_records(s, dyn))
        times.build = time.perf_counter() - t0
        t1 = time.perf_counter()
        self._place([e for e in (s, dyn) if e is not None], 2 if groups is not None else 0)
        if dyn is not None:
            self._write_encoded(dyn)
        if groups is not None:
            g0, recs = groups
            self.regions["primitive"].write(32 * g0, recs)
            self.regions["list"].write(0, np.array([g0, g0 + 1], dtype=np.uint32))
        self.regions["transmit"].write(0, transmit_records(self.materials))
        self._write_registers(s, dyn, groups)
        if self.uses_f32:
            if dyn is not None:
                self._write_f32_encoded(dyn)
            self._write_f32_frame(s if s is not None else dyn, groups[0] if groups else None, s, dyn)
        times.upload = time.perf_counter() - t1
        t2 = time.perf_counter()
        self.hal.write_block(CONTROL, self._control_words())
        self.hal.wait_for(CONTROL, "end", 1, timeout)
        times.render = time.perf_counter() - t2
        self._check_error()
        t3 = time.perf_counter()
        img = self.read_framebuffer()
        times.readback = time.perf_counter() - t3
        self.times = times
        return img

    @labelled
    def _write_registers(self, s, dyn, groups) -> None:
        lights = self.lights or [DEFAULT_LIGHT]
        self.hal.write_block(OPTION, option_words(self.camera, self.options, len(lights)))
        for i, light in enumerate(lights[:LIGHT.count]):
            self.hal.write_block(LIGHT, light_block(light), i)
        first = s if s is not None else dyn
        if first is None:
            ast = _ast_words(1, 0, np.zeros(3), np.zeros(3))
        else:
            root = first.node_start
            ast = _ast_words(2 if groups is not None else 1, root, first.tree.box_min, first.tree.box_max)
        self.hal.write_block(AST, ast)
        cfg = {k: self.regions[k].addr for k in ("node", "primitive", "list", "transmit", "primitive_info")}
        cfg.update(texture=0, framebuffer_0=self._fb[0], framebuffer_1=self._fb[0])
        self.hal.write_block(CONFIG, cfg)
        if first is None:
            # nothing to trace: an empty leaf so that the device walks a valid tree
            self.regions["node"].write(0, build_kdtree(np.zeros((0, 3, 3), np.float32)).nodes)

    def _control_words(self) -> np.ndarray:
        vals = pixel_geometry(self.camera, self.width, self.height)
        bg = self.options.background
        vals.update(width=self.surface[0], height=self.surface[1], fb_stride=self.surface[0],
                    background_r=bg[0], background_g=bg[1], background_b=bg[2],
                    chip_mask=0xE, start=1, cache_clear=1)
        return CONTROL.pack(vals)

    def _check_error(self) -> None:
        if not self.is_model:
            return
        code = int(self.hal.read_field(SIMX, "error_code"))
        if code:
            addr = int(self.hal.read_field(SIMX, "error_address"))
            self.hal.write32(SIMX.addr("error_code"), 0xFF)
            raise DeviceError(f"device reported error {code} ({SIMX_ERRORS.get(code, '?')}) "
                              f"at {addr:#x}")

    @labelled
    def read_framebuffer(self) -> np.ndarray:
        """framebuffer_0 decoded to (height, width, 3) uint8, cropped to the resolution."""
        sw, sh = self.surface
        raw = self.hal.read_mem(self._fb[0], 4 * sw * sh).view(np.uint32).reshape(sh, sw)
        raw = raw[:self.height, :self.width]
        mode = int(self.hal.read_field(OPTION, "rgba_mode"))
        shifts = FRAMEBUFFER_PACKING[mode]
        return np.stack([(raw >> np.uint32(shifts[c])) & np.uint32(0xFF) for c in range(3)],
                        axis=-1).astype(np.uint8)

    def report(self) -> dict[str, int]:
        """REPORT and (on the model) SIMX counters of the last frame."""
        out = {k: int(v) for k, v in self.hal.read_block(REPORT).items()}
        if self.is_model:
            out.update({k: int(v) for k, v in self.hal.read_block(SIMX).items()})
        return out


def _ast_words(n: int, root: int, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    words = AST.pack({"def_list_num": n, "def_list_addr": 0, "root_index": int(root)})
    lw, hw = f24_box_words(lo, hi)
    for i, c in enumerate("xyz"):
        words[AST.field(f"min_{c}").word] = lw[i]
        words[AST.field(f"max_{c}").word] = hw[i]
    words[AST.field("min_dist").word] = MIN_DIST
    return words


def _group_records(s: _Encoded, d: _Encoded) -> np.ndarray:
    lw, hw = f24_box_words(np.array([s.tree.box_min, d.tree.box_min]),
                           np.array([s.tree.box_max, d.tree.box_max]))
    return GROUP_BOX.pack(2, **{f"min_{c}": lw[:, i] for i, c in enumerate("xyz")},
                          **{f"max_{c}": hw[:, i] for i, c in enumerate("xyz")},
                          root=np.array([s.node_start, d.node_start], dtype=np.uint32))

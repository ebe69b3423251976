"""The driver kit's frame: scene into device memory and registers, START, wait, read back.

The order of the handshake follows HARDWARE.md section 3: geometry buffers, camera
(OPTION), lights, AST, CONTROL pixel geometry, CONFIG, transmit / primitive buffers, then the
register blocks with CONTROL last, which starts the frame; the driver polls CONTROL.end with
a timeout and reads framebuffer_0 back. Static geometry is encoded and uploaded once; the
dynamic part every frame, placed after it (HARDWARE.md 4.7).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from rchal.hal import Hal
from rchal.spec.records import FRAMEBUFFER_PACKING, GROUP_BOX, MATERIAL_COUNT
from rchal.spec.registers import AST, CONFIG, CONTROL, LIGHT, MATERIAL, OPTION, REPORT, SIMX, \
    SIMX_ERRORS, SIMX_ID
from .encode import (light_block, material_block, option_words, pixel_geometry,
                     primitive_info_records, transmit_records, triangle_records)
from .heap import DeviceHeap
from .scene import DEFAULT_LIGHT, Camera, Light, Material, Options, TriangleSet
from .tree import Tree, build_tree

FRAME_TIMEOUT = 30.0
MAX_RESOLUTION = 2048
MIN_DIST = 0x300000  # AST.min_dist as the vendor DDK writes it (2^-15)


class DeviceError(RuntimeError):
    """The device finished a frame with an error code in the SIMX block."""


def _round_up(x: int, m: int) -> int:
    return (x + m - 1) // m * m


@dataclass
class _Encoded:
    """One tree's encoded records and where they start (absolute indices)."""

    tree: Tree
    prims: np.ndarray
    infos: np.ndarray
    prim_start: int
    node_start: int
    list_start: int


@dataclass
class FrameTimes:
    """Seconds spent in each part of the last frame."""

    build: float = 0.0
    upload: float = 0.0
    render: float = 0.0
    readback: float = 0.0
    extra: dict = field(default_factory=dict)


class Driver:
    """Drives one device through a HAL: a driver developer's entry point."""

    def __init__(self, hal: Hal, width: int = 800, height: int = 480) -> None:
        self.hal = hal
        self.heap = DeviceHeap(hal.mem_size())
        self.camera = Camera()
        self.options = Options()
        self.materials: dict[int, Material] = {0: Material((1, 1, 1), (1, 1, 1), (0, 0, 0))}
        self.lights: list[Light] = []
        self._static: _Encoded | None = None
        self._regions: dict[str, tuple[int, int]] = {}
        self.static_uploads = 0
        self.times = FrameTimes()
        self.is_model = self.hal.read32(SIMX.offset()) == SIMX_ID
        self._fb: tuple[int, int] | None = None
        self.set_resolution(width, height)
        self._init_registers()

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
    def set_static(self, tris: TriangleSet | None) -> None:
        """Build and upload the static tree once; None removes the static scene."""
        t0 = time.perf_counter()
        if tris is None or len(tris) == 0:
            self._static = None
            return
        tree = build_tree(tris.vertices, 0, 16, 0)
        self._static = _Encoded(tree, triangle_records(tris), primitive_info_records(tris), 0, 0, 16)
        self.times.build = time.perf_counter() - t0
        self._upload_static()

    def _encode_dynamic(self, tris: TriangleSet) -> _Encoded:
        s = self._static
        if s is None:
            prim0, node0, list0 = 0, 0, 0
        else:
            prim0 = _round_up(s.prim_start + len(s.prims), 2)
            node0 = _round_up(s.node_start + len(s.tree.nodes), 8)
            list0 = _round_up(s.list_start + len(s.tree.lists), 16)
        tree = build_tree(tris.vertices, node0, list0, prim0)
        return _Encoded(tree, triangle_records(tris), primitive_info_records(tris), prim0, node0, list0)

    # memory
    def _region(self, name: str, nbytes: int) -> tuple[int, bool]:
        """Address of region ``name`` with room for ``nbytes``; True if it moved."""
        cur = self._regions.get(name)
        if cur is not None and cur[1] >= nbytes:
            return cur[0], False
        if cur is not None:
            self.heap.release(cur[0])
        cap = max(_round_up(max(nbytes, 1), 4096), 2 * (cur[1] if cur else 0))
        addr = self.heap.alloc(cap, 64)
        self._regions[name] = (addr, cap)
        return addr, True

    def _place(self, enc_static: _Encoded | None, enc_dyn: _Encoded | None, groups) -> bool:
        """Make room for everything; True when a region moved (static data must be rewritten)."""
        def end(attr, size, start_attr, extra=0):
            ends = [getattr(e, start_attr) + len(getattr_path(e, attr)) for e in (enc_static, enc_dyn) if e]
            return size * (max(ends, default=0) + extra)
        n_groups = 2 if groups is not None else 0
        moved = False
        for name, attr, size, start, extra in (
                ("node", "tree.nodes", 8, "node_start", 0), ("list", "tree.lists", 4, "list_start", 0),
                ("primitive", "prims", 32, "prim_start", n_groups + 1),
                ("primitive_info", "infos", 64, "prim_start", n_groups + 1)):
            _, m = self._region(name, end(attr, size, start, extra))
            moved |= m
        _, m = self._region("transmit", 8 * MATERIAL_COUNT)
        return moved | m

    def _write(self, region: str, index: int, size: int, data: np.ndarray) -> None:
        if data.size:
            self.hal.write_mem(self._regions[region][0] + index * size, data)

    def _write_encoded(self, e: _Encoded) -> None:
        self._write("node", e.node_start, 8, e.tree.nodes)
        self._write("list", e.list_start, 4, e.tree.lists)
        self._write("primitive", e.prim_start, 32, e.prims)
        self._write("primitive_info", e.prim_start, 64, e.infos)

    def _upload_static(self) -> None:
        t0 = time.perf_counter()
        self._place(self._static, None, None)
        self._write_encoded(self._static)
        self.static_uploads += 1
        self.times.upload = time.perf_counter() - t0

    # the frame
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
        moved = self._place(s, dyn, groups)
        if moved and s is not None:
            self._write_encoded(s)
            self.static_uploads += 1
        if dyn is not None:
            self._write_encoded(dyn)
        if groups is not None:
            g0, recs = groups
            self._write("primitive", g0, 32, recs)
            self._write("list", 0, 4, np.array([g0, g0 + 1], dtype=np.uint32))
        self._write("transmit", 0, 8, transmit_records(self.materials))
        self._write_registers(s, dyn, groups)
        times.upload = time.perf_counter() - t1
        t2 = time.perf_counter()
        self.hal.write_block(CONTROL, self._control_words())
        self.hal.wait_for(CONTROL, "end", 1, timeout)
        times.render = time.perf_counter() - t2
        self._check_error()
        t3 = time.perf_counter()
        img = self.read_framebuffer()
        times.readback = time.perf_counter() - t3
        if s is not None and self.times.build and self.static_uploads == 1:
            times.extra["static_build"] = self.times.build
        self.times = times
        return img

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
        cfg = {k: self._regions[k][0] for k in ("node", "primitive", "list", "transmit", "primitive_info")}
        cfg.update(texture=0, framebuffer_0=self._fb[0], framebuffer_1=self._fb[0])
        self.hal.write_block(CONFIG, cfg)
        if first is None:
            # nothing to trace: an empty leaf so that the device walks a valid tree
            self._write("node", 0, 8, build_tree(np.zeros((0, 3, 3), np.float32)).nodes)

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


def getattr_path(obj, path: str):
    for p in path.split("."):
        obj = getattr(obj, p)
    return obj


def _ast_words(n: int, root: int, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    vals = {"def_list_num": n, "def_list_addr": 0, "root_index": int(root)}
    vals.update({f"min_{c}": float(lo[i]) for i, c in enumerate("xyz")})
    vals.update({f"max_{c}": float(hi[i]) for i, c in enumerate("xyz")})
    words = AST.pack(vals)
    words[AST.field("min_dist").word] = MIN_DIST
    return words


def _group_records(s: _Encoded, d: _Encoded) -> np.ndarray:
    boxes = [(s.tree, s.node_start), (d.tree, d.node_start)]
    lo = np.array([b[0].box_min for b in boxes], dtype=np.float32)
    hi = np.array([b[0].box_max for b in boxes], dtype=np.float32)
    return GROUP_BOX.pack(2, min_x=lo[:, 0], min_y=lo[:, 1], min_z=lo[:, 2], max_x=hi[:, 0],
                          max_y=hi[:, 1], max_z=hi[:, 2],
                          root=np.array([b[1] for b in boxes], dtype=np.uint32))


"""The driver kit's frame: scene into device memory and registers, START, wait, read back.

The order of the handshake follows HARDWARE.md section 3: geometry buffers, camera
(OPTION), lights, AST, CONTROL pixel geometry, CONFIG, transmit / primitive buffers, then the
register blocks with CONTROL last, which starts the frame; the driver polls CONTROL.end with
a timeout and reads framebuffer_0 back. Static geometry is encoded and uploaded once; the
dynamic part every frame, placed after it (HARDWARE.md 4.7).

This module is what a real board receives. The device model's extensions (the SIMX block:
precision variants, force_full, error codes, and the f32 records of the variants f32 and
f64) are in ``rcddk.simx``; the driver reaches them through ``self.simx``, which is None for a
board, so a board only ever gets f24 records and only the f24 variant. The driver keeps the
triangles of the static scene, so a switch of variant re-sends what the new variant reads
without the application uploading its scene again.

Several boards (HARDWARE.md 8): ``Driver([hal, hal, ...])`` drives them as one through
``rcddk.boards.BoardSet``: ``self.hal`` is then its fan-out (every write to every board), the
surface is padded to whole 16-line blocks, and the frame's CONTROL, wait and readback are
per card (``BoardSet.render``); ``board_figures`` holds each card's part of the last frame.
One HAL, or a list of one, is the one-board driver, command for command as before.
"""
from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rchal.hal import Hal
from rchal.provenance import labelled
from rchal.spec.records import GROUP_BOX, MATERIAL_COUNT, framebuffer_rgb
from rchal.spec.registers import AST, CONFIG, CONTROL, LIGHT, MATERIAL, OPTION, REPORT, VARIANTS

from .boards import BLOCK_LINES, BoardFigures, BoardLost, BoardSet
from .encode import (f24_box_words, frame_values, light_block, material_block, option_words,
                     pixel_geometry, primitive_info_records, transmit_records, triangle_records)
from .heap import DeviceHeap
from .kdtree import KdTree, build_kdtree
from .regions import Region
from .scene import (DEFAULT_LIGHT, Camera, Light, Material, Options, TriangleSet, min_dist_word,
                    programmed_min_dist)
from .simx import F32_VARIANTS, DeviceError, GroupBoxes, Simx

__all__ = ["BoardLost", "DeviceError", "Driver", "FrameTimes", "FRAME_TIMEOUT", "MAX_RESOLUTION"]

FRAME_TIMEOUT = 30.0
MAX_RESOLUTION = 2048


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
    tris: TriangleSet


@dataclass
class FrameTimes:
    """Seconds spent in each part of the last frame."""

    build: float = 0.0
    upload: float = 0.0
    render: float = 0.0
    readback: float = 0.0


class Driver:
    """Drives one device through a HAL, or several boards through a HAL each: a driver
    developer's entry point."""

    def __init__(self, hals: Hal | Sequence[Hal], width: int = 800, height: int = 480,
                 precision: str | None = None) -> None:
        members = [hals] if isinstance(hals, Hal) else list(hals)
        if not members:
            raise ValueError("a driver of no device: expected a Hal or a list of them")
        self.boards = BoardSet(members) if len(members) > 1 else None
        hal = self.boards.hal if self.boards is not None else members[0]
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
        if self.boards is None:
            self.simx = Simx.detect(hal, self.heap)
        else:
            self.simx = Simx(hal, self.heap) if self.boards.all_models else None
        _check_resolution(width, height)
        self._fb_addr = self._set_surface(width, height)
        self._init_registers()
        self._static_gen = 0  # bumped by set_static: tells simx whether its f32 copy is current
        self.precision = self.simx.variant() if self.simx is not None else "f24"
        wanted = precision or getattr(hal.transport, "precision", None)
        if wanted:
            self.set_precision(wanted)

    # precision variants (DESIGN 6): the device model's, through rcddk.simx
    @property
    def is_model(self) -> bool:
        """True when the device is the software model (it answers SIMX.id)."""
        return self.simx is not None

    @property
    def uses_f32(self) -> bool:
        """True when the device reads the f32 extension records (model, variant f32 or f64)."""
        return self.simx is not None and self.precision in F32_VARIANTS

    def _f32_simx(self) -> Simx | None:
        """The extensions when the device reads the f32 records (variant f32 or f64), else None."""
        return self.simx if self.uses_f32 else None

    @labelled
    def set_precision(self, name: str) -> None:
        """Select the device's precision variant: f24 (default), f24x, f32 or f64.

        On the model this writes SIMX.variant (keeping force_full) and, for f32 / f64, sends
        the f32 records of the static scene if the device does not have them yet. A real
        board only computes in its own f24 arithmetic: anything but f24 is a ValueError.
        """
        if name not in VARIANTS:
            raise ValueError(f"precision {name!r}: expected one of {', '.join(VARIANTS)}")
        if self.simx is None:
            if name != "f24":
                raise ValueError(f"precision {name!r}: the device is a real board (SIMX.id does not "
                                 f"answer), which only takes f24 records; precision variants are "
                                 f"a feature of the device model")
            self.precision = name
            return
        self.simx.set_variant(name)
        self.precision = name
        if self.uses_f32 and self._static is not None:
            self._place([self._static], 0)
            self.simx.write_f32_static(self._static.tris, self._static_gen)

    def set_force_full(self, on: bool) -> None:
        """SIMX.force_full (model only): the device runs its full pipeline on every frame."""
        if self.simx is None:
            raise ValueError("force_full is a device-model register (SIMX); this is a real board")
        self.simx.set_force_full(on)

    # configuration
    def set_resolution(self, width: int, height: int) -> None:
        """Render size; any 1..2048 is accepted, the device surface is padded to 8."""
        _check_resolution(width, height)
        self.heap.release(self._fb_addr)
        self._fb_addr = self._set_surface(width, height)

    def _set_surface(self, width: int, height: int) -> int:
        """Size and padded surface (to 8, the DDK's; with several boards the height to whole
        16-line blocks, so that the bands cover every line); returns the address of a new
        framebuffer for it."""
        self.width, self.height = int(width), int(height)
        self.surface = (_round_up(self.width, 8),
                        _round_up(self.height, 8 if self.boards is None else BLOCK_LINES))
        self._bands = np.zeros((self.surface[1], self.surface[0]), dtype=np.uint32)
        return self.heap.alloc(4 * self.surface[0] * self.surface[1], 0x2000)

    @labelled
    def set_material(self, name: int, material: Material) -> None:
        if not 0 <= name < MATERIAL_COUNT:
            raise ValueError(f"material name {name}: expected 0..{MATERIAL_COUNT - 1}")
        self.materials[name] = material
        self.hal.write_block(MATERIAL, material_block(material), name)

    def _init_registers(self) -> None:
        for name, m in self.materials.items():
            self.hal.write_block(MATERIAL, material_block(m), name)
        self.hal.write_block(AST, _ast_words(1, 0, np.zeros(3), np.zeros(3), self.options.min_dist))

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
        self._upload_static(self._static)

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
        f32 = self._f32_simx()
        if f32 is not None:
            f32.place_f32(prims + n_groups + 1)

    @labelled
    def _write_encoded(self, e: _Encoded) -> None:
        r = self.regions
        r["node"].write(8 * e.node_start, e.tree.nodes)
        r["list"].write(4 * e.list_start, e.tree.lists)
        r["primitive"].write(32 * e.prim_start, e.prims)
        r["primitive_info"].write(64 * e.prim_start, e.infos)

    def _upload_static(self, static: _Encoded) -> None:
        self._place([static], 0)
        self._write_encoded(static)
        f32 = self._f32_simx()
        if f32 is not None:
            f32.write_f32_static(static.tris, self._static_gen)
        self.static_uploads += 1

    # the frame
    @labelled
    def render(self, dynamic: TriangleSet | None = None, timeout: float = FRAME_TIMEOUT) -> np.ndarray:
        """Render one frame; returns (height, width, 3) uint8, row 0 at the top."""
        times = FrameTimes()
        t0 = time.perf_counter()
        dyn = self._encode_dynamic(dynamic) if dynamic is not None and len(dynamic) else None
        s = self._static
        groups = _group_boxes(s, dyn) if s is not None and dyn is not None else None
        first = s if s is not None else dyn
        times.build = time.perf_counter() - t0
        t1 = time.perf_counter()
        self._place([e for e in (s, dyn) if e is not None], 2 if groups is not None else 0)
        if dyn is not None:
            self._write_encoded(dyn)
        if groups is not None:
            g0 = groups[0]
            self.regions["primitive"].write(32 * g0, _group_records(groups))
            self.regions["list"].write(0, np.array([g0, g0 + 1], dtype=np.uint32))
        self.regions["transmit"].write(0, transmit_records(self.materials))
        self._write_registers(first, groups is not None)
        f32 = self._f32_simx()
        if f32 is not None:
            if dyn is not None:
                f32.write_f32_triangles(dyn.tris, dyn.prim_start)
            lo, hi = _tree_box(first)
            frame = frame_values(self.camera, self.options, self.width, self.height, lo, hi,
                                 programmed_min_dist(self.options.min_dist))
            f32.write_f32_frame(frame, self.lights or [DEFAULT_LIGHT], self.materials, groups)
        times.upload = time.perf_counter() - t1
        if self.boards is not None:
            return self._render_boards(self.boards, times, timeout)
        t2 = time.perf_counter()
        self.hal.write_block(CONTROL, self._control_words())
        self.hal.wait_for(CONTROL, "end", 1, timeout)
        times.render = time.perf_counter() - t2
        if self.simx is not None:
            self.simx.check_error()
        t3 = time.perf_counter()
        img = self.read_framebuffer()
        times.readback = time.perf_counter() - t3
        self.times = times
        return img

    @labelled
    def _write_registers(self, first: _Encoded | None, grouped: bool) -> None:
        """OPTION, LIGHT, AST (the first tree, or both through the group boxes) and CONFIG."""
        lights = self.lights or [DEFAULT_LIGHT]
        self.hal.write_block(OPTION, option_words(self.camera, self.options, len(lights)))
        for i, light in enumerate(lights[:LIGHT.count]):
            self.hal.write_block(LIGHT, light_block(light), i)
        lo, hi = _tree_box(first)
        root = first.node_start if first is not None else 0
        self.hal.write_block(AST, _ast_words(2 if grouped else 1, root, lo, hi, self.options.min_dist))
        cfg: dict[str, int] = {k: self._region_addr(k)
                               for k in ("node", "primitive", "list", "transmit", "primitive_info")}
        cfg.update(texture=0, framebuffer_0=self._fb_addr, framebuffer_1=self._fb_addr)
        self.hal.write_block(CONFIG, cfg)
        if first is None:
            # nothing to trace: an empty leaf so that the device walks a valid tree
            self.regions["node"].write(0, build_kdtree(np.zeros((0, 3, 3), np.float32)).nodes)

    def _region_addr(self, name: str) -> int:
        addr = self.regions[name].addr
        if addr is None:
            raise RuntimeError(f"region {name} has no device memory yet (the frame places it first)")
        return addr

    @labelled
    def _render_boards(self, boards: BoardSet, times: FrameTimes, timeout: float) -> np.ndarray:
        """The frame on several boards: each card's CONTROL, wait and band (BoardSet.render)."""
        t2 = time.perf_counter()
        raw, times.readback = boards.render(self._control_values(), self._fb_addr, self.surface, timeout)
        times.render = time.perf_counter() - t2 - times.readback
        self._bands = raw
        img = self._decode(raw)
        self.times = times
        return img

    def _control_values(self) -> dict[str, float | int]:
        """The CONTROL fields of the whole frame."""
        vals: dict[str, float | int] = dict(pixel_geometry(self.camera, self.width, self.height))
        bg = self.options.background
        vals.update(width=self.surface[0], height=self.surface[1], fb_stride=self.surface[0],
                    background_r=bg[0], background_g=bg[1], background_b=bg[2],
                    chip_mask=0xE, start=1, cache_clear=1)
        return vals

    def _control_words(self) -> np.ndarray:
        return CONTROL.pack(self._control_values())

    @property
    def board_count(self) -> int:
        """The boards the frames are spread over (1 for one device)."""
        return 1 if self.boards is None else self.boards.count

    def board_names(self) -> list[str]:
        """Each board's name and clock, one line each."""
        if self.boards is not None:
            return self.boards.describe()
        return [f"board 0 ({getattr(self.hal.transport, 'url', '') or type(self.hal.transport).__name__})"]

    @property
    def board_figures(self) -> BoardFigures | None:
        """Each card's part of the last frame over several boards (None with one device)."""
        return None if self.boards is None else self.boards.figures

    def close(self) -> None:
        """Release the device (every board's link)."""
        (self.boards or self.hal).close()

    @labelled
    def read_framebuffer(self) -> np.ndarray:
        """framebuffer_0 decoded to (height, width, 3) uint8, cropped to the resolution (with
        several boards: the bands of the last frame, as read back from their cards)."""
        sw, sh = self.surface
        if self.boards is not None:
            return self._decode(self._bands)
        return self._decode(self.hal.read_mem(self._fb_addr, 4 * sw * sh).view(np.uint32).reshape(sh, sw))

    def _decode(self, raw: np.ndarray) -> np.ndarray:
        """Surface words (rows of the padded surface) to (height, width, 3) uint8, cropped."""
        return framebuffer_rgb(raw[:self.height, :self.width], int(self.hal.read_field(OPTION, "rgba_mode")))

    def report(self) -> dict[str, int]:
        """REPORT and (on the model) SIMX counters of the last frame (with several boards the
        first board's; every card's ticks are in ``board_figures``)."""
        out = {k: int(v) for k, v in self.hal.read_block(REPORT).items()}
        if self.simx is not None:
            out.update(self.simx.counters())
        return out


def _check_resolution(width: int, height: int) -> None:
    if not (1 <= width <= MAX_RESOLUTION and 1 <= height <= MAX_RESOLUTION):
        raise ValueError(f"resolution {width}x{height}: expected 1..{MAX_RESOLUTION} each")


def _tree_box(e: _Encoded | None) -> tuple[np.ndarray, np.ndarray]:
    """The scene box of a tree (zeros for no tree)."""
    return (e.tree.box_min, e.tree.box_max) if e is not None else (np.zeros(3), np.zeros(3))


def _ast_words(n: int, root: int, lo: np.ndarray, hi: np.ndarray, min_dist: float) -> np.ndarray:
    words = AST.pack({"def_list_num": n, "def_list_addr": 0, "root_index": int(root)})
    lw, hw = f24_box_words(lo, hi)
    for i, c in enumerate("xyz"):
        words[AST.field(f"min_{c}").word] = lw[i]
        words[AST.field(f"max_{c}").word] = hw[i]
    words[AST.field("min_dist").word] = min_dist_word(min_dist)
    return words


def _group_boxes(s: _Encoded, d: _Encoded) -> GroupBoxes:
    """Two group boxes (static, dynamic) in the even slot after the dynamic primitives."""
    e = d.prim_start + len(d.prims)
    return (e if e % 2 == 0 else e + 1, np.array([s.tree.box_min, d.tree.box_min]),
            np.array([s.tree.box_max, d.tree.box_max]),
            np.array([s.node_start, d.node_start], dtype=np.uint32))


def _group_records(groups: GroupBoxes) -> np.ndarray:
    """f24 group_box records of the group boxes."""
    _, lo, hi, roots = groups
    lw, hw = f24_box_words(lo, hi)
    return GROUP_BOX.pack(len(roots), **{f"min_{c}": lw[:, i] for i, c in enumerate("xyz")},
                          **{f"max_{c}": hw[:, i] for i, c in enumerate("xyz")}, root=roots)

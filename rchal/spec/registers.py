"""The register map of the RayCore 1000 (HARDWARE.md section 2), declared once.

Each block is a table of fields in the style of QEMU's REG32/FIELD: name, byte offset in the
block, bit range, type (``u`` unsigned or ``f24``), access (``ro`` read-only, ``rw``,
``w1c`` write-one-to-clear) and reset value. The HAL, the driver kit and the device model
all read these tables; nothing else in the project spells a register offset.

Bits that no field covers are reserved: they read as 0 and writes to them are ignored.

The ``SIMX`` block at byte 0x8000 is this project's simulator extension (DESIGN.md
section 6): it is not part of the vendor hardware, and a real board answers its ID word with
something other than "RCSX".
"""
from __future__ import annotations

from dataclasses import dataclass, field as dc_field
from typing import Iterable, Mapping

import numpy as np

from .numformats import f24_decode, f24_decode_array, f24_encode_array

RO, RW, W1C = "ro", "rw", "w1c"
U, F24 = "u", "f24"


@dataclass(frozen=True)
class Field:
    """One register field: ``offset`` is the byte offset of its word inside the block."""

    name: str
    offset: int
    lsb: int
    width: int
    kind: str = U
    access: str = RW
    reset: int = 0
    doc: str = ""

    @property
    def word(self) -> int:
        return self.offset // 4

    @property
    def mask(self) -> int:
        return ((1 << self.width) - 1) << self.lsb

    @property
    def msb(self) -> int:
        return self.lsb + self.width - 1

    def value(self, word: int) -> float | int:
        """The field's value in ``word``, the DWORD that holds it (f24 fields as floats)."""
        raw = (int(word) & self.mask) >> self.lsb
        return f24_decode(raw) if self.kind == F24 else raw


@dataclass(frozen=True)
class Block:
    """A register block; ``count`` instances at ``base + i * stride`` (arrays of blocks)."""

    name: str
    base: int
    dwords: int
    fields: tuple[Field, ...]
    count: int = 1
    stride: int = 0
    doc: str = ""
    _by_name: dict = dc_field(default_factory=dict, compare=False, repr=False)
    _reset: list = dc_field(default_factory=list, compare=False, repr=False)
    """The reset DWORDs as ints (pack starts from them: a driver packs several blocks a frame)."""

    def __post_init__(self) -> None:
        self._reset.extend([0] * self.dwords)
        for f in self.fields:
            if f.name in self._by_name:
                raise ValueError(f"{self.name}: field {f.name} declared twice")
            if not 0 <= f.word < self.dwords or f.msb > 31 or f.offset % 4:
                raise ValueError(f"{self.name}.{f.name}: outside the block's {self.dwords} DWORDs")
            self._by_name[f.name] = f
            self._reset[f.word] |= (f.reset << f.lsb) & f.mask

    def offset(self, index: int = 0) -> int:
        """Byte offset of instance ``index`` of this block in register space."""
        if not 0 <= index < self.count:
            raise IndexError(f"{self.name}[{index}]: expected 0..{self.count - 1}")
        return self.base + index * self.stride

    def field(self, name: str) -> Field:
        try:
            return self._by_name[name]
        except KeyError:
            raise KeyError(f"{self.name} has no field {name!r}; fields: "
                           f"{', '.join(self._by_name)}") from None

    def addr(self, name: str, index: int = 0) -> int:
        """Byte address in register space of the word holding field ``name``."""
        return self.offset(index) + self.field(name).offset

    def reset_words(self) -> np.ndarray:
        return np.array(self._reset, dtype=np.uint32)

    def access_masks(self) -> tuple[np.ndarray, np.ndarray]:
        """(writable mask, write-one-to-clear mask) per DWORD of one instance."""
        rw = np.zeros(self.dwords, dtype=np.uint32)
        w1c = np.zeros(self.dwords, dtype=np.uint32)
        for f in self.fields:
            if f.access == RW:
                rw[f.word] |= np.uint32(f.mask)
            elif f.access == W1C:
                w1c[f.word] |= np.uint32(f.mask)
        return rw, w1c

    def pack(self, values: Mapping[str, float | int], base: np.ndarray | None = None) -> np.ndarray:
        """DWORDs of one instance with ``values`` set (f24 fields take floats, encoded in one
        array call: a scalar encode per field was most of a frame's register packing)."""
        words = list(self._reset) if base is None else np.asarray(base, dtype=np.uint32).tolist()
        fields = [self.field(name) for name in values]
        f24 = [float(v) for f, v in zip(fields, values.values()) if f.kind == F24]
        coded = iter(f24_encode_array(np.array(f24, dtype=np.float64)).tolist() if f24 else ())
        for f, value in zip(fields, values.values()):
            raw = next(coded) if f.kind == F24 else int(value)
            if raw < 0 or raw >> f.width:
                raise ValueError(f"{self.name}.{f.name} = {value}: does not fit in {f.width} bits")
            words[f.word] = (words[f.word] & ~f.mask) | (raw << f.lsb)
        return np.array(words, dtype=np.uint32)

    def unpack(self, words: Iterable[int]) -> dict[str, float | int]:
        """Field values of one instance from its DWORDs (f24 fields as floats)."""
        w = np.asarray(list(words) if not isinstance(words, np.ndarray) else words, dtype=np.uint32)
        if w.size != self.dwords:
            raise ValueError(f"{self.name}: expected {self.dwords} DWORDs, got {w.size}")
        ints = w.tolist()
        raws = [(ints[f.word] & f.mask) >> f.lsb for f in self.fields]
        f24 = iter(f24_decode_array(np.array([r for f, r in zip(self.fields, raws) if f.kind == F24],
                                             dtype=np.uint32)).tolist())
        return {f.name: next(f24) if f.kind == F24 else r for f, r in zip(self.fields, raws)}


def _f(name, offset, lsb=0, width=32, kind=U, access=RW, reset=0, doc=""):
    return Field(name, offset, lsb, width, kind, access, reset, doc)


def _f24(name, offset, access=RW, reset=0, doc=""):
    return Field(name, offset, 0, 24, F24, access, reset, doc)


def _xyz(prefix, offset, access=RW, doc=""):
    return tuple(_f24(f"{prefix}_{c}", offset + 4 * i, access, doc=doc) for i, c in enumerate("xyz"))


def _rgb(prefix, offset, doc=""):
    return tuple(_f24(f"{prefix}_{c}", offset + 4 * i, doc=doc) for i, c in enumerate("rgb"))


MAGIC = 0x43524153  # "SARC"

INFO = Block("INFO", 0x00000, 4, (
    _f("magic_code", 0x00, access=RO, reset=MAGIC, doc='0x43524153, "SARC"'),
    _f("series_id", 0x04, 0, 16, access=RO, reset=1, doc="product series"),
    _f("raycore_id", 0x08, 0, 16, access=RO, reset=1000, doc="core id (model: 1000)"),
    _f("ddr_size", 0x08, 16, 4, access=RO, reset=4,
       doc="model: log2(DDR size / 16 MiB); vendor definitions conflict (HARDWARE 2.1)"),
    _f("build_time", 0x0C, access=RO, doc="build date; 0 in the model"),
), doc="identification, read-only")

CONFIG = Block("CONFIG", 0x00020, 8, (
    _f("node", 0x00, doc="device byte address of the kd-node buffer"),
    _f("primitive", 0x04, doc="triangle / group-box records"),
    _f("list", 0x08, doc="leaf list entries"),
    _f("transmit", 0x0C, doc="512 transmit records"),
    _f("primitive_info", 0x10, doc="primitive info records"),
    _f("texture", 0x14, doc="texture base; material texture words are relative to it"),
    _f("framebuffer_0", 0x18, doc="render target"),
    _f("framebuffer_1", 0x1C, doc="written with framebuffer_0"),
), doc="memory base addresses")

CONTROL = Block("CONTROL", 0x00080, 16, (
    _f("width", 0x00, 0, 16, doc="render width in pixels (max 2048)"),
    _f("height", 0x00, 16, 16, doc="render height in pixels"),
    _f24("pixel_size_x", 0x04, doc="world size of a pixel step along basis0"),
    _f24("pixel_size_y", 0x08, doc="along basis1"),
    _f24("start_x", 0x0C, doc="image-plane coordinate of column 0"),
    _f24("start_y", 0x10, doc="image-plane coordinate of row 0"),
    *_rgb("background", 0x14, doc="colour of primary misses"),
    _f("core_thread_end", 0x20, 0, 24, access=RO, doc="device status"),
    _f("chip_mask", 0x20, 24, 4, doc="FPGA only; DDK writes 0xE"),
    _f("ddr_init_done", 0x20, 30, 1, access=RO, reset=1, doc="FPGA only"),
    _f("interrupt_enable", 0x20, 31, 1, doc="DDK writes 0"),
    _f("tnl_timeout_cnt", 0x24, 0, 16, doc="DDK writes 0"),
    _f("interrupt_mask", 0x28, doc="DDK writes 0"),
    _f("tnl_timeout", 0x2C, 0, 30, access=W1C, doc="interrupt status"),
    _f("thread_end", 0x2C, 30, 1, access=W1C, doc="set at the end of a frame"),
    _f("fb_write_done", 0x2C, 31, 1, access=W1C, doc="set at the end of a frame"),
    _f("fb_stride", 0x30, doc="framebuffer line stride in pixels"),
    _f("sw_reset", 0x3C, 0, 1, doc="ignored by the model; DDK writes 0"),
    _f("start", 0x3C, 1, 1, doc="a write with 1 starts a frame"),
    _f("end", 0x3C, 2, 1, access=RO, doc="set by the device when the frame is complete"),
    _f("cache_clear", 0x3C, 3, 1, doc="ignored by the model; DDK writes 1"),
), doc="frame control; always the last block written per frame")

OPTION = Block("OPTION", 0x00100, 22, (
    _f("shadow", 0x00, 0, 1, doc="trace shadow rays"),
    _f("color_shadow", 0x00, 1, 1, doc="coloured transmittance shadows"),
    _f("lod", 0x00, 2, 1, doc="mip-level selection on"),
    _f("super_sampling", 0x00, 3, 1),
    _f("adaptive_render", 0x00, 4, 1),
    _f("normal_map", 0x00, 5, 1, doc="normal mapping globally allowed"),
    _f("rgba_mode", 0x00, 16, 2, doc="framebuffer packing: 0 ABGR, 1 BGRA, 2 ARGB, 3 RGBA"),
    _f("light_number", 0x04, 0, 4, doc="active light slots 1..8"),
    _f("adaptive_size", 0x04, 8, 6),
    _f("camera_atten", 0x04, 16, 1),
    _f("ray_bounce", 0x04, 24, 4, doc="max secondary-ray depth 0..14"),
    _f24("threshold_weight", 0x0C, doc="secondary-ray weight threshold"),
    *_xyz("eye", 0x10, doc="ray origin"),
    *_xyz("basis0", 0x1C, doc="right"),
    *_xyz("basis1", 0x28, doc="row direction (-up: row 0 is the top)"),
    *_xyz("basis2", 0x34, doc="backward = normalize(eye - center)"),
    _f24("distance", 0x40, doc="eye to image plane"),
    _f24("camera_atten_start", 0x44),
    _f24("camera_atten_end", 0x48),
    _f24("camera_atten_w0", 0x4C),
    _f24("camera_atten_w1", 0x50),
    _f24("camera_atten_w2", 0x54),
), doc="render options and camera")

RAY_KINDS = ("primary", "shadow", "reflection", "refraction", "texture_shadow", "other")
"""The kinds of ray REPORT counts: ray_count_<k> counts the rays of kind RAY_KINDS[k]."""

REPORT = Block("REPORT", 0x01000, 16, (
    _f("tick_count", 0x00, access=RO, doc="modelled cycles of the last frame"),
    _f("frame_write_address", 0x04, access=RO),
    _f("bus_read_req_count", 0x08, access=RO),
    *(_f(f"ray_count_{i}", 0x20 + 4 * i, access=RO, doc=kind.replace("_", " ") + " rays")
      for i, kind in enumerate(RAY_KINDS)),
), doc="statistics of the last frame, read-only")

AST = Block("AST", 0x03000, 14, (
    _f("def_list_num", 0x00, doc="top-level groups: 1 or 2"),
    _f("def_list_addr", 0x04, doc="list index of the group table"),
    _f("root_index", 0x08, 0, 24, doc="root node of group 0"),
    *_xyz("min", 0x0C, doc="AABB of group 0"),
    *_xyz("max", 0x18),
    *_xyz("translate", 0x24, doc="unused"),
    _f24("ao_dist", 0x30, doc="reserved"),
    _f24("min_dist", 0x34, doc="minimum hit distance (DDK: 2^-15)"),
), doc="acceleration structure: top level")

LIGHT = Block("LIGHT", 0x10000, 24, (
    *_xyz("position", 0x00), *_xyz("direction", 0x0C),
    _f24("cos_in", 0x18), _f24("cos_out", 0x1C), _f24("falloff", 0x20),
    *_rgb("ambient", 0x24), *_rgb("diffuse", 0x30), *_rgb("specular", 0x3C),
    _f24("atten_start", 0x48), _f24("atten_end", 0x4C),
    _f24("atten_w0", 0x50), _f24("atten_w1", 0x54), _f24("atten_w2", 0x58),
    _f("type", 0x5C, 0, 2, doc="0 point, 1 directional, 2 spot"),
    _f("atten_enable", 0x5C, 2, 1),
), count=8, stride=0x80, doc="light slots (24 of the 32 DWORDs of a slot are registers)")

TEXWORD_FIELDS = (
    ("address", 0, 18), ("log_width", 18, 4), ("log_height", 22, 4), ("repeat_u", 26, 1),
    ("repeat_v", 27, 1), ("mirror_u", 28, 1), ("mirror_v", 29, 1), ("mipmap", 30, 1),
    ("enable", 31, 1),
)
"""Sub-fields of a material texture word: (name, lsb, width). address is in 4 KB units."""

MATERIAL = Block("MATERIAL", 0x20000, 16, (
    *_rgb("ambient", 0x00), *_rgb("diffuse", 0x0C), *_rgb("specular", 0x18),
    _f24("specular_level", 0x24), _f24("specular_exponent", 0x28),
    _f24("reflectance", 0x2C), _f24("transmittance", 0x30),
    _f24("refraction_index", 0x34, doc="1/eta (0 when eta = 0)"),
    *(_f(f"texture_{n}", 0x38, lsb, w) for n, lsb, w in TEXWORD_FIELDS),
    *(_f(f"normal_{n}", 0x3C, lsb, w) for n, lsb, w in TEXWORD_FIELDS),
), count=512, stride=0x40, doc="materials 0..511")

SIMX_ID = 0x58534352  # "RCSX" as little-endian bytes
DEFAULT_CLOCK_MHZ = 100
"""The device model's clock unless it is given one: the vendor emulator's (HARDWARE.md 9.4)."""
MAX_CLOCK_MHZ = 1000
"""The highest clock a device model may be given (SIMX.clock_mhz)."""
BOARD_CLOCK_MHZ = 84
"""A real board's clock when it does not say (the Arria V board's, HARDWARE.md 9.4)."""

VARIANTS = ("f24", "f64", "f24x", "f32")
"""Precision variants by their SIMX.variant code."""

SIMX_COUNTERS = ("node_visits", "triangle_tests", "texel_fetches", "shadow_rays", "secondary_rays")

UNIT_TOP_LEVEL, UNIT_TEXTURE, UNIT_SHADOW, UNIT_SECONDARY = 1, 2, 4, 8
SIMX_UNITS = {UNIT_TOP_LEVEL: "top_level", UNIT_TEXTURE: "texture", UNIT_SHADOW: "shadow",
              UNIT_SECONDARY: "secondary"}
"""Bits of SIMX.units_used: the units the kernel of the last frame contained. top_level: the
loop over several trees (def_list_num > 1); texture: texel fetches (a used material enables
a diffuse or normal texture); shadow: shadow rays (OPTION.shadow and a light whose diffuse or
specular is not 0); secondary: reflection / refraction rays (ray_bounce > 0 and a used
material that reflects, transmits or has a texture that may cut out)."""

SIMX_ERRORS = {
    0: "none",
    1: "memory access out of range",
    2: "node index out of range",
    3: "list index out of range",
    4: "primitive index out of range",
    5: "watchdog: step limit reached",
    6: "traversal stack overflow",
    7: "bad texture word",
    8: "bad resolution",
    9: "bad register value",
    10: "saturated or non-finite value",
}
"""SIMX.error_code values."""

(ERR_NONE, ERR_MEMORY, ERR_NODE, ERR_LIST, ERR_PRIMITIVE, ERR_WATCHDOG, ERR_STACK, ERR_TEXTURE,
 ERR_RESOLUTION, ERR_REGISTER, ERR_SATURATED) = range(11)
"""The SIMX_ERRORS codes by name, in code order."""
if tuple(SIMX_ERRORS) != tuple(range(ERR_SATURATED + 1)):
    raise ValueError(f"SIMX_ERRORS codes {tuple(SIMX_ERRORS)}: expected 0..{ERR_SATURATED}, "
                     "one ERR_* name each")

SIMX = Block("SIMX", 0x08000, 32, (
    _f("id", 0x00, access=RO, reset=SIMX_ID, doc='"RCSX": the software model answers'),
    _f("version", 0x04, 0, 16, access=RO, reset=2,
       doc="2: clock_mhz and first_row exist (1: they read 0 and are not honoured)"),
    _f("variant", 0x08, 0, 4, doc="precision: " + ", ".join(f"{i} {v}" for i, v in enumerate(VARIANTS))),
    _f("force_full", 0x08, 8, 1, doc="run every unit even when the frame does not need it"),
    _f("error_code", 0x0C, 0, 8, access=W1C, doc="first error of the last frame (write 1s to clear)"),
    _f("error_address", 0x10, access=RO, doc="address or index that caused error_code"),
    _f("watchdog", 0x14, reset=0, doc="max traversal steps per ray; 0 = the model's default"),
    _f("frame_count", 0x18, access=RO, doc="frames rendered since reset"),
    *(_f(f"{name}", 0x1C + 4 * i, access=RO, doc="last frame") for i, name in enumerate(SIMX_COUNTERS)),
    _f("units_used", 0x30, 0, 8, access=RO,
       doc="units in the last frame's kernel: " + ", ".join(f"{k} {v}" for k, v in SIMX_UNITS.items())),
    _f("f32_enable", 0x34, 0, 1, doc="1: the f32 extension records below are valid; variants f32 "
                                     "and f64 read their values from them (0: from the f24 records)"),
    _f("f32_primitive", 0x38, doc="device byte address of triangle_f32 / group_box_f32 records "
                                  "(40 bytes, parallel to CONFIG.primitive)"),
    _f("f32_primitive_info", 0x3C, doc="primitive_info_f32 records (64 bytes, parallel to "
                                       "CONFIG.primitive_info)"),
    _f("f32_state", 0x40, doc="f32 state block: frame_f32 at +0, light_f32[8] at +0x100, "
                              "material_f32[512] at +0x400"),
    _f("clock_mhz", 0x44, 0, 16, access=RO, reset=DEFAULT_CLOCK_MHZ,
       doc="the board's clock the model stands for (HARDWARE.md 9.4's GetClockMHz; inproc "
           "?clock_mhz=, serve --clock-mhz): the host's estimate of a frame is tick_count * "
           "4096 / clock_mhz microseconds"),
    _f("first_row", 0x48, 0, 16,
       doc="several boards (HARDWARE.md 8): the row of the full frame that this card's row 0 is; "
           "primary rays of row y go through start.y + (first_row + y) * pixel_size.y, so each "
           "band is the full frame's, bit for bit (0: one board, or the vendor's per-card start.y)"),
), doc="simulator extension (not vendor hardware)")

BLOCKS: tuple[Block, ...] = (INFO, CONFIG, CONTROL, OPTION, REPORT, AST, SIMX, LIGHT, MATERIAL)

REGISTER_SPACE_BYTES = MATERIAL.base + MATERIAL.count * MATERIAL.stride
"""Bytes of register space the model decodes (0 .. end of MATERIAL[511])."""


def block_by_name(name: str) -> Block:
    for b in BLOCKS:
        if b.name == name:
            return b
    raise KeyError(f"no register block {name!r}; blocks: {', '.join(b.name for b in BLOCKS)}")


def _check_no_overlap() -> None:
    spans = sorted((b.base + i * b.stride, b.base + i * b.stride + 4 * b.dwords, b.name)
                   for b in BLOCKS for i in range(b.count))
    for (_, e0, n0), (s1, _, n1) in zip(spans, spans[1:]):
        if s1 < e0:
            raise ValueError(f"register blocks {n0} and {n1} overlap")


_check_no_overlap()

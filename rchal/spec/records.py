"""The memory records of the RayCore 1000 (HARDWARE.md section 4), declared once.

A record is a bit stream over little-endian DWORDs: stream bit b is bit (b mod 32) of DWORD
b // 32, and a field of ``width`` bits at stream bit ``bit`` may straddle two DWORDs. The
vendor packs its consecutive 24-bit fields this way. ``Record.pack`` and ``Record.unpack``
work on whole numpy arrays of records: (N, dwords) uint32.

The ``*_F32`` records are the simulator's extension memory format (DESIGN.md section 6,
the ``f32`` and ``f64`` precision variants): the same values as the hardware's records, held
as IEEE float32 words (kind ``f32``) instead of f24, so that nothing is quantised. Only the
device model reads them (the DDK writes them when SIMX.id answers and the variant is f32 or
f64); a real board only ever gets the f24 records.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field as dc_field
from typing import Mapping

import numpy as np

from .numformats import f24_decode_array, f24_encode_array

U, F24, F32 = "u", "f24", "f32"


@dataclass(frozen=True)
class RField:
    """A field of a record: stream bit offset, width and type (``u``, ``f24`` or ``f32``).

    An ``f32`` field is a whole DWORD holding an IEEE float32 bit pattern.
    """

    name: str
    bit: int
    width: int
    kind: str = U
    doc: str = ""


@dataclass(frozen=True)
class Record:
    """A memory record layout of ``size`` bytes."""

    name: str
    size: int
    fields: tuple[RField, ...]
    constant: Mapping[str, int] = dc_field(default_factory=dict)
    doc: str = ""

    def __post_init__(self) -> None:
        used = 0
        for f in self.fields:
            m = ((1 << f.width) - 1) << f.bit
            if used & m or f.bit + f.width > 8 * self.size:
                raise ValueError(f"{self.name}.{f.name}: overlaps or runs past the record")
            if f.kind == F32 and (f.width != 32 or f.bit % 32):
                raise ValueError(f"{self.name}.{f.name}: an f32 field is one whole DWORD")
            used |= m

    @property
    def dwords(self) -> int:
        return self.size // 4

    def field(self, name: str) -> RField:
        for f in self.fields:
            if f.name == name:
                return f
        raise KeyError(f"{self.name} has no field {name!r}; fields: "
                       f"{', '.join(f.name for f in self.fields)}")

    def pack(self, n: int | None = None, **values) -> np.ndarray:
        """Records as an (N, dwords) uint32 array. Unnamed fields are 0 (or their constant).

        f24 fields take floats (encoded with the hardware's truncation) unless the argument
        is an unsigned integer array, which is taken as raw f24 words; f32 fields take floats
        (rounded to float32) or raw uint32 bit patterns the same way.
        """
        if n is None:
            n = max((np.size(v) for v in values.values()), default=1)
        # every field is at most 32 bits wide: built in uint32 words (a shift past bit 31
        # drops the bits the next DWORD takes), with no 64-bit temporaries and one scratch
        # row for the shifted bits (a temporary per field would be a fresh array to fault
        # in, a measurable share of packing a big tree)
        words = np.zeros((n, self.dwords), dtype=np.uint32)
        shifted = np.empty(n, dtype=np.uint32)
        merged = dict(self.constant)
        merged.update(values)
        for name, value in merged.items():
            f = self.field(name)
            v = np.broadcast_to(np.asarray(value), (n,))
            if f.kind == F24 and v.dtype.kind == "f":
                raw = f24_encode_array(v)
            elif f.kind == F32 and v.dtype.kind == "f":
                raw = np.ascontiguousarray(v, dtype=np.float32).view(np.uint32)
            else:
                if v.dtype.kind == "f" or (v.dtype.kind == "i" and v.size and v.min() < 0):
                    raise ValueError(f"{self.name}.{name}: unsigned integers expected, got {v.dtype}")
                if v.size and int(v.max()) >> f.width:
                    wide = v.astype(np.uint64)
                    bad = int(wide[(wide >> np.uint64(f.width)) != 0][0])
                    raise ValueError(f"{self.name}.{name} = {bad}: does not fit in {f.width} bits")
                raw = v.astype(np.uint32, copy=False)
            word, shift = divmod(f.bit, 32)
            if shift == 0:
                words[:, word] |= raw
            else:
                np.left_shift(raw, np.uint32(shift), out=shifted)
                words[:, word] |= shifted
            if shift + f.width > 32:
                np.right_shift(raw, np.uint32(32 - shift), out=shifted)
                words[:, word + 1] |= shifted
        return words

    def raw(self, words: np.ndarray, name: str) -> np.ndarray:
        """Raw bits of one field of every record in ``words`` ((N, dwords) or flat)."""
        w = np.asarray(words, dtype=np.uint32).reshape(-1, self.dwords)
        f = self.field(name)
        word, shift = divmod(f.bit, 32)
        v = w[:, word].astype(np.uint64) >> np.uint64(shift)   # only the DWORDs the field is in
        if shift + f.width > 32:
            v |= w[:, word + 1].astype(np.uint64) << np.uint64(32 - shift)
        return (v & np.uint64((1 << f.width) - 1)).astype(np.uint32)

    def is_run(self, names: tuple[str, ...]) -> bool:
        """The fields ``names`` lie back to back in the records' bit stream, in that order,
        all of one width (a run, which the encoder and the decoder move at once)."""
        fs = [self.field(n) for n in names]
        return all(f.width == fs[0].width and f.bit == fs[0].bit + i * fs[0].width
                   for i, f in enumerate(fs))

    def raw_run(self, words: np.ndarray, names: tuple[str, ...]) -> np.ndarray:
        """(N, k) raw bits of the fields ``names``, a run (``is_run``) from a byte boundary
        and whole bytes wide (such as a run of f24 fields): read from the records' bytes in
        one pass instead of field by field."""
        f0 = self.field(names[0])
        if f0.bit % 8 or f0.width % 8 or f0.width > 32 or not self.is_run(names):
            raise ValueError(f"{self.name}: fields {', '.join(names)} are not a byte-aligned run "
                             f"of fields of one width of whole bytes (at most 32 bits)")
        b = np.ascontiguousarray(words, dtype="<u4").reshape(-1).view(np.uint8)
        n, nb, start = b.size // self.size, f0.width // 8, f0.bit // 8
        if n == 0:
            return np.zeros((0, len(names)), dtype=np.uint32)
        if start + nb * (len(names) - 1) + 4 > self.size:   # the last field's DWORD read runs past
            b = np.concatenate([b, np.zeros(4, np.uint8)])
        # a little-endian DWORD read at each field's first byte (unaligned, strided), masked
        at = np.ndarray((n, len(names)), dtype="<u4", buffer=b, offset=start,
                        strides=(self.size, nb))
        return at & np.uint32((1 << f0.width) - 1) if f0.width < 32 else at.astype(np.uint32)

    def unpack(self, words: np.ndarray) -> dict[str, np.ndarray]:
        """Every field of every record: f24 and f32 fields as float32, the others as uint32."""
        out = {}
        for f in self.fields:
            r = self.raw(words, f.name)
            out[f.name] = f24_decode_array(r) if f.kind == F24 else r.view(np.float32) if f.kind == F32 else r
        return out


def _seq24(names, start=0, kind=F24):
    return tuple(RField(n, start + 24 * i, 24, kind) for i, n in enumerate(names))


KD_NODE = Record("kd_node", 8, (
    RField("number", 0, 24, U, "inner: split position (f24 bits); leaf: primitive count"),
    RField("index", 24, 24, U, "inner: right child node index; leaf: first list index"),
    RField("axis", 48, 3, U, "0 x, 1 y, 2 z, 3 leaf"),
), doc="kd-tree node; the left child of an inner node is the next node")

AXIS_LEAF = 3

LIST_ENTRY = Record("list_entry", 4, (RField("primitive", 0, 32, U, "absolute primitive index"),),
                    doc="leaf list entry")

PRIM_TYPE_TRIANGLE, PRIM_TYPE_GROUP = 0, 1

_PRIM_FLAGS = (
    RField("mat_index", 224, 12, U, "material name"),
    RField("axis", 236, 2, U, "projection axis k"),
    RField("transmittance_shadow", 238, 1),
    RField("texture_only", 239, 1),
    RField("texture_alpha_shadow", 240, 1),
    RField("type", 241, 2, U, "0 triangle, 1 group box"),
)

TRIANGLE = Record("triangle", 32, (
    *_seq24(("bd", "cd", "bnu", "bnv", "cnu", "cnv", "nd", "nu", "nv")),
    *_PRIM_FLAGS,
), doc="Wald triangle record (ALGORITHMS.md section 3)")

GROUP_BOX = Record("group_box", 32, (
    RField("max_z", 0, 24, F24), RField("max_y", 24, 24, F24), RField("min_z", 48, 24, F24),
    RField("root", 120, 24, U, "root node index of the group's tree"),
    RField("min_y", 144, 24, F24), RField("min_x", 168, 24, F24), RField("max_x", 192, 24, F24),
    RField("type", 241, 2, U),
), constant={"type": PRIM_TYPE_GROUP}, doc="top-level group box, in a primitive slot")

PRIMITIVE_INFO = Record("primitive_info", 64, (
    *_seq24(("n0_x", "n0_y", "n0_z", "n1_x", "n1_y", "n1_z", "n2_x", "n2_y", "n2_z",
             "u0", "v0", "u1", "v1", "u2", "v2", "base_lod")),
    RField("mat_index", 384, 12, U),
    RField("transmittance_shadow", 398, 1),
    RField("texture_only", 399, 1),
    RField("texture_alpha_shadow", 400, 1),
), doc="per-primitive normals (or T, B, N for normal maps), texture coordinates, LOD base")

TRANSMIT = Record("transmit", 8, (
    RField("r", 0, 16, U, "f16"), RField("g", 16, 16, U, "f16"), RField("b", 32, 16, U, "f16"),
    RField("a", 48, 16, U, "unused, 0"),
), doc="shadow transmittance per material (index = material name)")

MATERIAL_COUNT = 512
LIGHT_COUNT = 8


def _seq32(names, start=0):
    return tuple(RField(n, start + 32 * i, 32, F32) for i, n in enumerate(names))


def _flags_at(bit):
    """The flag fields of a triangle record's last DWORD, at the same offsets inside it."""
    return tuple(RField(f.name, bit + f.bit - 224, f.width, f.kind, f.doc) for f in _PRIM_FLAGS)


TRI_COEFFICIENTS = ("bd", "cd", "bnu", "bnv", "cnu", "cnv", "nd", "nu", "nv")

TRIANGLE_F32 = Record("triangle_f32", 40, (
    *_seq32(TRI_COEFFICIENTS),
    *_flags_at(288),
), doc="extension (f32 format): the Wald record as float32; DWORD 9 holds the flags at the bit "
       "positions DWORD 7 of a triangle record has them. Slot i parallels primitive slot i")

GROUP_BOX_F32 = Record("group_box_f32", 40, (
    *_seq32(("min_x", "min_y", "min_z", "max_x", "max_y", "max_z")),
    RField("root", 192, 24, U, "root node index of the group's tree"),
    *(f for f in _flags_at(288) if f.name == "type"),
), constant={"type": PRIM_TYPE_GROUP},
    doc="extension (f32 format): a group box as float32, in the f32 slot of its group-box primitive")

INFO_VALUES = tuple(f"n{i}_{c}" for i in range(3) for c in "xyz") + \
    tuple(f"{c}{i}" for i in range(3) for c in "uv") + ("base_lod",)

PRIMITIVE_INFO_F32 = Record("primitive_info_f32", 64, _seq32(INFO_VALUES),
                            doc="extension (f32 format): normals, texture coordinates and LOD base "
                                "as float32; slot i parallels primitive slot i (flags: TRIANGLE_F32)")

FRAME_F32_VALUES = ("eye_x", "eye_y", "eye_z", "basis0_x", "basis0_y", "basis0_z",
                    "basis1_x", "basis1_y", "basis1_z", "basis2_x", "basis2_y", "basis2_z",
                    "distance", "pixel_size_x", "pixel_size_y", "start_x", "start_y",
                    "background_r", "background_g", "background_b", "threshold_weight",
                    "min_dist", "camera_atten_start", "camera_atten_end", "camera_atten_w0",
                    "camera_atten_w1", "camera_atten_w2",
                    "min_x", "min_y", "min_z", "max_x", "max_y", "max_z")
"""The f24 register fields of OPTION, CONTROL and AST that FRAME_F32 repeats, in its order."""

FRAME_F32 = Record("frame_f32", 144, _seq32(FRAME_F32_VALUES),
                   doc="extension (f32 format): the frame's f24 registers (OPTION camera and "
                       "threshold, CONTROL pixel geometry and background, AST box and min_dist) "
                       "as float32, same names")

LIGHT_F32_VALUES = ("position_x", "position_y", "position_z", "direction_x", "direction_y",
                    "direction_z", "cos_in", "cos_out", "falloff", "ambient_r", "ambient_g",
                    "ambient_b", "diffuse_r", "diffuse_g", "diffuse_b", "specular_r",
                    "specular_g", "specular_b", "atten_start", "atten_end", "atten_w0",
                    "atten_w1", "atten_w2")
"""The f24 fields of a LIGHT slot, in register order (type and atten_enable stay in LIGHT)."""

LIGHT_F32 = Record("light_f32", 96, _seq32(LIGHT_F32_VALUES),
                   doc="extension (f32 format): one LIGHT slot's f24 fields as float32")

MATERIAL_F32_VALUES = ("ambient_r", "ambient_g", "ambient_b", "diffuse_r", "diffuse_g",
                       "diffuse_b", "specular_r", "specular_g", "specular_b", "specular_level",
                       "specular_exponent", "reflectance", "transmittance", "refraction_index",
                       "transmit_r", "transmit_g", "transmit_b")
"""A MATERIAL slot's f24 fields in register order, then its transmit record (shadow
transmittance per channel) unquantised (texture words stay in MATERIAL)."""

MATERIAL_F32 = Record("material_f32", 80, _seq32(MATERIAL_F32_VALUES),
                      doc="extension (f32 format): one MATERIAL slot's f24 fields and its "
                          "transmit record as float32")

F32_STATE_FRAME = 0
F32_STATE_LIGHTS = 0x100
F32_STATE_MATERIALS = 0x400
F32_STATE_BYTES = F32_STATE_MATERIALS + MATERIAL_COUNT * MATERIAL_F32.size
"""Byte layout of the f32 state block at SIMX.f32_state: FRAME_F32 at +0, LIGHT_F32[8] at
+0x100, MATERIAL_F32[512] at +0x400 (index = material name)."""

RECORDS: tuple[Record, ...] = (KD_NODE, LIST_ENTRY, TRIANGLE, GROUP_BOX, PRIMITIVE_INFO, TRANSMIT,
                               TRIANGLE_F32, GROUP_BOX_F32, PRIMITIVE_INFO_F32, FRAME_F32,
                               LIGHT_F32, MATERIAL_F32)

FRAMEBUFFER_PACKING = {
    0: (0, 8, 16, 24),   # ABGR: R bits 7:0, G 15:8, B 23:16, A 31:24
    1: (8, 16, 24, 0),   # BGRA
    2: (16, 8, 0, 24),   # ARGB
    3: (24, 16, 8, 0),   # RGBA
}
"""OPTION.rgba_mode -> bit position of (R, G, B, A) in a framebuffer word (HARDWARE.md 7)."""


def framebuffer_rgb(words: np.ndarray, rgba_mode: int) -> np.ndarray:
    """Framebuffer words (h, w) uint32 to (h, w, 3) uint8 R, G, B by FRAMEBUFFER_PACKING.

    Every channel is a whole byte of its word, so each is copied out of the words' bytes
    (which byte holds bit 8 k depends on the host's byte order) rather than shifted and
    masked word by word: a third of the time (docs/performance.md)."""
    shifts = FRAMEBUFFER_PACKING[rgba_mode]
    words = np.ascontiguousarray(words, dtype=np.uint32)
    data = words.view(np.uint8).reshape(*words.shape, 4)
    out = np.empty((*words.shape, 3), dtype=np.uint8)
    for c in range(3):
        out[..., c] = data[..., shifts[c] // 8 if sys.byteorder == "little" else 3 - shifts[c] // 8]
    return out

TEXEL_SHIFT = (24, 16, 8, 0)
"""Bit positions of R, G, B, A in a texel word (HARDWARE.md 6.2)."""

TEXTURE_ALIGN = 0x2000
TEXTURE_ADDRESS_UNIT = 0x1000
MIN_TEXTURE_LOG, MAX_TEXTURE_LOG = 4, 10
MEMORY_BURST = 64


def texel_index(x: np.ndarray, y: np.ndarray, width: int) -> np.ndarray:
    """DWORD index of texel (x, y) inside a level of ``width``: 8x8 tiles of 4x4 quads."""
    x = np.asarray(x, dtype=np.int64)
    y = np.asarray(y, dtype=np.int64)
    return ((y & ~7) * width + (x & ~7) * 8 + (y & 4) * 8 + (x & 4) * 4 + (y & 3) * 4 + (x & 3))


def mip_level_offset(level: int, log_w: int, log_h: int) -> int:
    """DWORD offset of mip ``level`` inside a texture of 2^log_w x 2^log_h texels."""
    return ((4 ** level - 1) // 3) << (log_w + log_h + 2 - 2 * level)


def mip_level_count(log_w: int, log_h: int) -> int:
    """Levels of a generated mip chain: down to the level whose smaller side is 8."""
    return min(log_w, log_h) - 2

"""What only the device model receives: its extension block SIMX and the f32 records.

The vendor's handshake (``rcddk.driver``) is the whole of what a real board gets. The
software model decodes one more register block, SIMX (DESIGN.md 6, docs/precision.md), that
no board has: it answers SIMX.id with "RCSX", takes a precision variant and a force_full
switch, reports an error code and address for a frame it could not finish, and counts work.
In the variants f32 and f64 it also reads float32 copies of the triangles, primitive infos
and group boxes and a state block of frame, light and material values (rchal.spec.records
``*_F32``), from memory the SIMX pointers name. ``Simx.detect`` returns None for a board,
so the driver holds one optional object and every model-only write goes through it.
"""
from __future__ import annotations

import numpy as np

from rchal.hal import Hal
from rchal.provenance import labelled
from rchal.spec.records import F32_STATE_BYTES, PRIMITIVE_INFO_F32, TRIANGLE_F32
from rchal.spec.registers import SIMX, SIMX_ERRORS, SIMX_ID, VARIANTS

from .encode import (f32_state_block, group_records_f32, primitive_info_records_f32,
                     triangle_records_f32)
from .heap import DeviceHeap
from .regions import Region
from .scene import Light, Material, TriangleSet

F32_VARIANTS = ("f32", "f64")
"""Variants that read the f32 extension records."""

F32_POINTERS = ("f32_enable", "f32_primitive", "f32_primitive_info", "f32_state")
"""SIMX fields written as one run of words after each frame's f32 records."""

GroupBoxes = tuple[int, np.ndarray, np.ndarray, np.ndarray]
"""(first primitive slot, (G, 3) minima, (G, 3) maxima, (G,) root nodes) of the group boxes."""


class DeviceError(RuntimeError):
    """The device finished a frame with an error code in the SIMX block."""


def check_error(hal: Hal) -> None:
    """Raise DeviceError for the error code of the model's last frame, and clear it."""
    code = int(hal.read_field(SIMX, "error_code"))
    if code:
        addr = int(hal.read_field(SIMX, "error_address"))
        hal.write32(SIMX.addr("error_code"), 0xFF)
        raise DeviceError(f"device reported error {code} ({SIMX_ERRORS.get(code, '?')}) at {addr:#x}")


class Simx:
    """The device model's extensions, written through the HAL of one model."""

    def __init__(self, hal: Hal, heap: DeviceHeap) -> None:
        self.hal, self.heap = hal, heap
        self.f32_regions: dict[str, Region] | None = None
        self._static_generation: int | None = None

    @classmethod
    def detect(cls, hal: Hal, heap: DeviceHeap) -> Simx | None:
        """The extensions when the device answers SIMX.id with "RCSX"; None for a real board."""
        return cls(hal, heap) if hal.read32(SIMX.offset()) == SIMX_ID else None

    def _write_field(self, name: str, value: int) -> None:
        f = SIMX.field(name)
        addr = SIMX.addr(name)
        word = self.hal.read32(addr)
        self.hal.write32(addr, (word & ~f.mask) | (value << f.lsb))

    def variant(self) -> str:
        """The variant the device computes in now (f24 for a code it does not name)."""
        code = int(self.hal.read_field(SIMX, "variant"))
        return VARIANTS[code] if code < len(VARIANTS) else "f24"

    def set_variant(self, name: str) -> None:
        """SIMX.variant (the other fields of its word, force_full among them, kept)."""
        self._write_field("variant", VARIANTS.index(name))

    def set_force_full(self, on: bool) -> None:
        """SIMX.force_full: the device runs its full pipeline on every frame."""
        self._write_field("force_full", int(bool(on)))

    def check_error(self) -> None:
        """Raise DeviceError for the error code of the last frame, and clear it."""
        check_error(self.hal)

    def counters(self) -> dict[str, int]:
        """Every SIMX field: the extension counters of the last frame among them."""
        return {k: int(v) for k, v in self.hal.read_block(SIMX).items()}

    # the f32 extension records (variants f32 and f64)
    def place_f32(self, slots: int) -> None:
        """Make the f32 regions large enough for ``slots`` primitive records."""
        if self.f32_regions is None:
            self.f32_regions = {name: Region(name, self.hal, self.heap) for name in
                                ("primitive_f32", "primitive_info_f32", "state_f32")}
        r = self.f32_regions
        r["primitive_f32"].ensure(TRIANGLE_F32.size * slots)
        r["primitive_info_f32"].ensure(PRIMITIVE_INFO_F32.size * slots)
        r["state_f32"].ensure(F32_STATE_BYTES)

    def _regions(self) -> dict[str, Region]:
        if self.f32_regions is None:
            raise RuntimeError("f32 records written before place_f32 made their regions")
        return self.f32_regions

    @labelled
    def write_f32_triangles(self, tris: TriangleSet, prim_start: int) -> None:
        """float32 triangle and primitive info records of ``tris`` from slot ``prim_start``."""
        r = self._regions()
        r["primitive_f32"].write(TRIANGLE_F32.size * prim_start, triangle_records_f32(tris))
        r["primitive_info_f32"].write(PRIMITIVE_INFO_F32.size * prim_start,
                                      primitive_info_records_f32(tris))

    def write_f32_static(self, tris: TriangleSet, generation: int) -> None:
        """The static scene's f32 records from slot 0, unless the device holds ``generation``.

        The records stay on the device while the variant changes, so returning to f32 or
        f64 sends nothing for a static scene the device already has.
        """
        if generation != self._static_generation:
            self.write_f32_triangles(tris, 0)
            self._static_generation = generation

    @labelled
    def write_f32_frame(self, frame: dict[str, float], lights: list[Light],
                        materials: dict[int, Material], groups: GroupBoxes | None) -> None:
        """The f32 state block, the group boxes' f32 slots and the SIMX pointers to them."""
        r = self._regions()
        if groups is not None:
            slot, lo, hi, roots = groups
            r["primitive_f32"].write(TRIANGLE_F32.size * slot, group_records_f32(lo, hi, roots))
        r["state_f32"].write(0, f32_state_block(frame, lights, materials))
        first = SIMX.field(F32_POINTERS[0]).word
        assert [SIMX.field(n).word for n in F32_POINTERS] == list(range(first, first + 4))
        self.hal.write_words(SIMX.addr(F32_POINTERS[0]), np.array(
            [1, r["primitive_f32"].addr, r["primitive_info_f32"].addr, r["state_f32"].addr],
            dtype=np.uint32))

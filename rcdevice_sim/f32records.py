"""The f32 extension format (DESIGN.md 6): what the f32 and f64 variants read instead of f24.

Models: nothing of the hardware -- the simulator's extension. With SIMX.f32_enable = 1 the
driver has written, next to the f24 image, float32 copies of every value the f24 records and
registers hold (rchal.spec.records ``*_F32``): triangle_f32 / group_box_f32 slots parallel to
the primitive slots at SIMX.f32_primitive, primitive_info_f32 slots at
SIMX.f32_primitive_info, and the state block at SIMX.f32_state (frame_f32, light_f32[8],
material_f32[512]). The structure of the frame -- the trees, the lists, which primitives are
used, flags, material names, texture words, light types -- still comes from the f24 image
and the registers (``scene.SceneDecoder``); only the values are taken from here.
Choices: a record outside device memory is error 1 (memory access) with its address; a used
record or a state value that is not finite is error 10 (saturated or non-finite value),
with the primitive index or the state block address. Decoded arrays are cached per memory
generation, as the f24 decoder does. With f32_enable = 0 nothing is read and the f32 / f64
variants compute on the f24 values (so a memory image without extension records renders).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rchal.spec.records import (F32_STATE_BYTES, F32_STATE_FRAME, F32_STATE_LIGHTS,
                                F32_STATE_MATERIALS, FRAME_F32_VALUES, GROUP_BOX_F32,
                                INFO_VALUES, LIGHT_COUNT, LIGHT_F32, MATERIAL_COUNT, MATERIAL_F32,
                                PRIMITIVE_INFO_F32, TRI_COEFFICIENTS, TRIANGLE_F32)
from rchal.spec.registers import AST, CONFIG, ERR_MEMORY, ERR_SATURATED, SIMX
from .abi import L_TYPE, MAT_COLS
from .memory import DeviceMemory
from .regfile import RegisterFile
from .scene import MalformedImage


@dataclass
class F32Values:
    """The float32 values of one frame (None fields: not present, use the f24 ones)."""

    tri: np.ndarray            # (P, 9) Wald coefficients
    info_n: np.ndarray         # (P, 9)
    info_uv: np.ndarray        # (P, 6)
    info_lod: np.ndarray       # (P,)
    groups: np.ndarray         # (G, 7) min, max, root (float64; root exact)
    frame: dict                # FRAME_F32 name -> float
    lights: np.ndarray         # (8, L_TYPE) LIGHT_F32 values in register order
    materials: np.ndarray      # (512, MAT_COLS) MATERIAL_F32 values in register order
    transmit: np.ndarray       # (512, 3) shadow transmittance per material


class F32Decoder:
    """Reads the f32 extension records of the primitives a frame uses, cached per generation."""

    def __init__(self, mem: DeviceMemory) -> None:
        self.mem = mem
        self._cache: dict[str, tuple[tuple, object]] = {}

    def _region(self, name: str, addr: int, nbytes: int, decode):
        if addr % 4 or not self.mem.in_range(addr, nbytes):
            raise MalformedImage(ERR_MEMORY, addr, f"f32 {name} records of {nbytes} bytes "
                                                   "outside device memory")
        key = (addr, nbytes, self.mem.generation_of(addr, nbytes))
        hit = self._cache.get(name)
        if hit is not None and hit[0] == key:
            return hit[1]
        value = decode(self.mem.words[addr // 4:(addr + nbytes) // 4])
        self._cache[name] = (key, value)
        return value

    def decode(self, regs: RegisterFile, n_prim: int, used: np.ndarray) -> F32Values:
        """The values for primitive slots 0..n_prim-1 (``used``: the slots the trees list)."""
        simx = SIMX.unpack(regs.block_words(SIMX))
        prim_addr, info_addr = int(simx["f32_primitive"]), int(simx["f32_primitive_info"])
        state_addr = int(simx["f32_state"])
        tri = self._region("primitive", prim_addr, TRIANGLE_F32.size * n_prim, _decode_tri)
        info = self._region("primitive_info", info_addr, PRIMITIVE_INFO_F32.size * n_prim, _decode_info)
        state = self._region("state", state_addr, F32_STATE_BYTES, _decode_state)
        used = np.asarray(used, dtype=np.int64)
        for arr in (tri, info[0], info[1], info[2][:, None]):
            bad = used[~np.isfinite(arr[used]).all(axis=1)]
            if bad.size:
                raise MalformedImage(ERR_SATURATED, int(bad[0]), "non-finite value in an f32 record")
        frame, lights, materials, transmit = state
        bad = [k for k, v in frame.items() if not np.isfinite(v)]
        if bad or not (np.isfinite(lights).all() and np.isfinite(materials).all()
                       and np.isfinite(transmit).all()):
            raise MalformedImage(ERR_SATURATED, state_addr, "non-finite value in the f32 state block"
                                 + (f" ({', '.join(bad)})" if bad else ""))
        groups = self._groups(regs, frame, prim_addr)
        return F32Values(tri, info[0], info[1], info[2], groups, frame, lights, materials, transmit)

    def _groups(self, regs: RegisterFile, frame: dict, prim_addr: int) -> np.ndarray:
        """Group 0 from the frame's AST box; groups 1.. from their group_box_f32 slots."""
        ast = AST.unpack(regs.block_words(AST))
        cfg = CONFIG.unpack(regs.block_words(CONFIG))
        rows = [[frame[f"min_{c}"] for c in "xyz"] + [frame[f"max_{c}"] for c in "xyz"]
                + [float(ast["root_index"])]]
        for g in range(1, int(ast["def_list_num"])):
            p = int(self.mem.words[(int(cfg["list"]) + 4 * (int(ast["def_list_addr"]) + g)) // 4])
            addr = prim_addr + GROUP_BOX_F32.size * p
            if not self.mem.in_range(addr, GROUP_BOX_F32.size):
                raise MalformedImage(ERR_MEMORY, addr, "f32 group box outside device memory")
            rec = GROUP_BOX_F32.unpack(self.mem.words[addr // 4:addr // 4 + GROUP_BOX_F32.dwords])
            row = [float(rec[k][0]) for k in ("min_x", "min_y", "min_z", "max_x", "max_y", "max_z")]
            if not np.isfinite(row).all():
                raise MalformedImage(ERR_SATURATED, p, "non-finite value in an f32 group box")
            rows.append(row + [float(rec["root"][0])])
        return np.array(rows, dtype=np.float64)


def _decode_tri(w: np.ndarray) -> np.ndarray:
    r = w.reshape(-1, TRIANGLE_F32.dwords)[:, :len(TRI_COEFFICIENTS)]
    return np.ascontiguousarray(r).view(np.float32)


def _decode_info(w: np.ndarray):
    v = np.ascontiguousarray(w.reshape(-1, PRIMITIVE_INFO_F32.dwords)).view(np.float32)
    assert len(INFO_VALUES) == 16
    return (np.ascontiguousarray(v[:, :9]), np.ascontiguousarray(v[:, 9:15]),
            np.ascontiguousarray(v[:, 15]))


def _decode_state(w: np.ndarray):
    f = np.ascontiguousarray(w).view(np.float32)
    s = F32_STATE_FRAME // 4
    frame = {k: float(f[s + i]) for i, k in enumerate(FRAME_F32_VALUES)}
    s = F32_STATE_LIGHTS // 4
    lights = f[s:s + LIGHT_COUNT * LIGHT_F32.dwords].reshape(LIGHT_COUNT, LIGHT_F32.dwords)
    s = F32_STATE_MATERIALS // 4
    mats = f[s:s + MATERIAL_COUNT * MATERIAL_F32.dwords].reshape(MATERIAL_COUNT, MATERIAL_F32.dwords)
    return (frame, np.ascontiguousarray(lights[:, :L_TYPE]), np.ascontiguousarray(mats[:, :MAT_COLS]),
            np.ascontiguousarray(mats[:, MAT_COLS:MAT_COLS + 3]))

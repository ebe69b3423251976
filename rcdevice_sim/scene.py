"""What the device reads from its memory and registers for one frame, decoded to arrays.

Models: the fetch side of the pipeline. The top level (AST registers and the group-box
primitives of list[def_list_addr + 1 ..]) names the trees; a bounded walk over each tree
validates every index it meets (nodes, list runs, primitives) against device memory and
learns how many records there are, and only those records are decoded (with the spec's
Record tables) into structure-of-arrays for the kernels. Decoded arrays are cached and
reused until a write touches the memory they came from (memory generations).
Does not model: caches and bus timing.
Choices: a right child must have a larger index than its parent (the builder's pre-order
layout); anything else is reported as a malformed image, which also rules out cycles.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from rchal.spec.numformats import f24_decode_array
from rchal.spec.records import (GROUP_BOX, KD_NODE, PRIM_TYPE_GROUP, PRIMITIVE_INFO,
                                TRIANGLE)
from rchal.spec.registers import AST, CONFIG, LIGHT, MATERIAL, SIMX_ERRORS
from .memory import DeviceMemory
from .regfile import RegisterFile
from .units.shading import LIGHT_COLS, MAT_COLS

ERR_NODE, ERR_LIST, ERR_PRIM, ERR_WATCHDOG, ERR_MEMORY = 2, 3, 4, 5, 1
MAX_SCAN_STEPS = 1 << 24


class MalformedImage(Exception):
    """The memory image cannot be rendered: ``code`` is a SIMX error code."""

    def __init__(self, code: int, address: int, what: str) -> None:
        super().__init__(f"{SIMX_ERRORS[code]}: {what} (address/index {address:#x})")
        self.code = code
        self.address = address


@njit(cache=True)
def scan_tree(words, node_w, list_w, prim_w, root, n_words, max_steps, out):
    """Walk a tree from ``root``; out = [max node, max list end, max prim, error, bad index].

    ``*_w`` are the DWORD indices of the buffers in ``words``. Returns nothing; errors are
    reported in ``out[3]`` (a SIMX error code) and ``out[4]``.
    """
    stack = np.empty(4096, dtype=np.int64)
    sp = 0
    stack[sp] = root
    sp += 1
    steps = 0
    while sp > 0:
        sp -= 1
        n = stack[sp]
        steps += 1
        if steps > max_steps:
            out[3] = ERR_WATCHDOG
            out[4] = n
            return
        w = node_w + 2 * n
        if n < 0 or w + 1 >= n_words:
            out[3] = ERR_NODE
            out[4] = n
            return
        w0 = np.int64(words[w])
        w1 = np.int64(words[w + 1])
        number = w0 & 0xFFFFFF
        index = (w0 >> 24) | ((w1 & 0xFFFF) << 8)
        axis = (w1 >> 16) & 7
        if n > out[0]:
            out[0] = n
        if axis == 3:
            lw = list_w + index
            if lw + number > n_words:
                out[3] = ERR_LIST
                out[4] = index
                return
            if index + number > out[1]:
                out[1] = index + number
            for e in range(number):
                p = np.int64(words[lw + e])
                if prim_w + 8 * p + 8 > n_words:
                    out[3] = ERR_PRIM
                    out[4] = p
                    return
                if p > out[2]:
                    out[2] = p
        elif axis < 3:
            if index <= n:
                out[3] = ERR_NODE
                out[4] = index
                return
            if sp + 2 > stack.shape[0]:
                out[3] = ERR_WATCHDOG
                out[4] = n
                return
            stack[sp] = index
            stack[sp + 1] = n + 1
            sp += 2
        else:
            out[3] = ERR_NODE
            out[4] = n
            return


@dataclass
class SceneArrays:
    """Structure-of-arrays of one frame's geometry (indices are absolute)."""

    groups: np.ndarray        # (G, 7) float64: min(3), max(3), root
    node_split: np.ndarray    # (M,) float32: split (inner) or primitive count (leaf)
    node_index: np.ndarray    # (M,) int64
    node_axis: np.ndarray     # (M,) int32
    lists: np.ndarray         # (L,) int64
    tri: np.ndarray           # (P, 9) float32: bd cd bnu bnv cnu cnv nd nu nv
    tri_axis: np.ndarray      # (P,) int32
    tri_mat: np.ndarray       # (P,) int32
    tri_flags: np.ndarray     # (P,) int32: bit0 transmittance_shadow, bit1 texture_only, bit2 alpha
    info_n: np.ndarray        # (P, 9) float32 normals (or T, B, N)
    info_uv: np.ndarray       # (P, 6) float32
    info_lod: np.ndarray      # (P,) float32


class SceneDecoder:
    """Decodes the geometry of a frame, caching each region until memory under it changes."""

    def __init__(self, mem: DeviceMemory) -> None:
        self.mem = mem
        self._cache: dict[str, tuple[tuple, object]] = {}

    def _cached(self, name: str, addr: int, nbytes: int, decode):
        key = (addr, nbytes, self.mem.generation_of(addr, nbytes))
        hit = self._cache.get(name)
        if hit is not None and hit[0] == key:
            return hit[1]
        value = decode(self.mem.read(addr, nbytes))
        self._cache[name] = (key, value)
        return value

    def _check(self, addr: int, nbytes: int, what: str) -> None:
        if addr % 4 or not self.mem.in_range(addr, nbytes):
            raise MalformedImage(ERR_MEMORY, addr, f"{what} of {nbytes} bytes outside device memory")

    def groups(self, regs: RegisterFile, cfg: dict) -> np.ndarray:
        """Top-level groups from AST and the group-box primitives."""
        ast = AST.unpack(regs.block_words(AST))
        rows = [[ast["min_x"], ast["min_y"], ast["min_z"], ast["max_x"], ast["max_y"],
                 ast["max_z"], ast["root_index"]]]
        n = int(ast["def_list_num"])
        if n < 1 or n > 64:
            raise MalformedImage(9, AST.addr("def_list_num"), f"def_list_num = {n}, expected 1..64")
        for g in range(1, n):
            la = cfg["list"] + 4 * (int(ast["def_list_addr"]) + g)
            self._check(la, 4, "group list entry")
            p = int(self.mem.words[la // 4])
            pa = cfg["primitive"] + 32 * p
            self._check(pa, 32, "group box")
            rec = GROUP_BOX.unpack(self.mem.read(pa, 32).view(np.uint32))
            if int(rec["type"][0]) != PRIM_TYPE_GROUP:
                raise MalformedImage(ERR_PRIM, p, "group list entry does not reference a group box")
            rows.append([rec["min_x"][0], rec["min_y"][0], rec["min_z"][0], rec["max_x"][0],
                         rec["max_y"][0], rec["max_z"][0], rec["root"][0]])
        return np.array(rows, dtype=np.float64)

    def decode(self, regs: RegisterFile) -> SceneArrays:
        cfg = CONFIG.unpack(regs.block_words(CONFIG))
        for k in ("node", "list", "primitive", "primitive_info"):
            if cfg[k] % 4 or cfg[k] >= self.mem.size:
                raise MalformedImage(ERR_MEMORY, cfg[k], f"CONFIG.{k} outside device memory")
        groups = self.groups(regs, cfg)
        out = np.array([-1, 0, -1, 0, 0], dtype=np.int64)
        for root in groups[:, 6]:
            scan_tree(self.mem.words, cfg["node"] // 4, cfg["list"] // 4, cfg["primitive"] // 4,
                      int(root), self.mem.words.size, MAX_SCAN_STEPS, out)
            if out[3]:
                raise MalformedImage(int(out[3]), int(out[4]), "while walking the kd tree")
        n_nodes, n_list, n_prim = int(out[0]) + 1, int(out[1]), int(out[2]) + 1
        self._check(cfg["primitive_info"], 64 * n_prim, "primitive info")
        nodes = self._cached("node", cfg["node"], 8 * n_nodes, _decode_nodes)
        lists = self._cached("list", cfg["list"], 4 * n_list,
                             lambda b: b.view(np.uint32).astype(np.int64))
        tris = self._cached("primitive", cfg["primitive"], 32 * n_prim, _decode_triangles)
        info = self._cached("primitive_info", cfg["primitive_info"], 64 * n_prim, _decode_info)
        return SceneArrays(groups, *nodes, lists, *tris, *info)


def _decode_nodes(b: np.ndarray):
    f = KD_NODE.unpack(b.view(np.uint32))
    axis = f["axis"].astype(np.int32)
    split = np.where(axis < 3, f24_decode_array(f["number"]), f["number"].astype(np.float32))
    return split.astype(np.float32), f["index"].astype(np.int64), axis


def _decode_triangles(b: np.ndarray):
    f = TRIANGLE.unpack(b.view(np.uint32))
    coef = np.stack([f[k] for k in ("bd", "cd", "bnu", "bnv", "cnu", "cnv", "nd", "nu", "nv")], axis=1)
    flags = (f["transmittance_shadow"] | (f["texture_only"] << 1) | (f["texture_alpha_shadow"] << 2))
    return (np.ascontiguousarray(coef, dtype=np.float32), f["axis"].astype(np.int32),
            f["mat_index"].astype(np.int32), flags.astype(np.int32))


def _decode_info(b: np.ndarray):
    f = PRIMITIVE_INFO.unpack(b.view(np.uint32))
    n = np.stack([f[f"n{i}_{c}"] for i in range(3) for c in "xyz"], axis=1)
    uv = np.stack([f[f"{c}{i}"] for i in range(3) for c in "uv"], axis=1)
    return (np.ascontiguousarray(n, dtype=np.float32), np.ascontiguousarray(uv, dtype=np.float32),
            f["base_lod"].astype(np.float32))


def decode_materials(regs: RegisterFile) -> tuple[np.ndarray, np.ndarray]:
    """(512, MAT_COLS) float32 material values and (512, 2) uint32 texture / normal words."""
    s = MATERIAL.base // 4
    w = regs.words[s:s + MATERIAL.count * MATERIAL.stride // 4].reshape(MATERIAL.count, -1)
    vals = f24_decode_array(w[:, :MAT_COLS])
    return np.ascontiguousarray(vals), np.ascontiguousarray(w[:, 14:16])


def decode_lights(regs: RegisterFile, count: int) -> np.ndarray:
    """(count, LIGHT_COLS) float32 light values: 23 f24 values, type, attenuation on."""
    s = LIGHT.base // 4
    w = regs.words[s:s + LIGHT.count * LIGHT.stride // 4].reshape(LIGHT.count, -1)[:count]
    out = np.zeros((count, LIGHT_COLS), dtype=np.float32)
    out[:, :23] = f24_decode_array(w[:, :23])
    out[:, 23] = w[:, 23] & 3
    out[:, 24] = (w[:, 23] >> 2) & 1
    return out

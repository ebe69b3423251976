"""What the device reads from its memory and registers for one frame, decoded to arrays.

Models: the fetch side of the pipeline. The top level (AST registers and the group-box
primitives of list[def_list_addr + 1 ..]) names the trees; a bounded walk over each tree
validates every index it meets (nodes, list runs, primitives) against device memory and
learns how many records there are, and only those records are decoded (with the spec's
Record tables) into structure-of-arrays for the kernels. Decoded arrays are cached and
reused until a write touches the memory they came from (memory generations); the walk
itself is skipped when neither the registers that name the trees nor the memory it read
changed. The variant's float copies (float64 for f64) are made once per decode.
Does not model: caches and bus timing.
Choices (all reported as a malformed image, SIMX error codes): a node reached twice (a cycle
or a shared subtree: the builder emits a tree) or out of memory is error 2; an axis field
above 3 is error 2; a list run past memory is error 3; a primitive out of memory, of a type
other than triangle in a leaf, with projection axis 3 or a material name above 511 is error
4; a used triangle or primitive-info record holding a saturated f24 value (magnitude
0x7FFFFF: no finite scene produces it) is error 10; the walk takes at most 2^24 steps
(nodes plus list entries) per frame, error 5.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from rchal.spec.numformats import F24_MAX_MAG, f16_decode_array, f24_decode_array
from rchal.spec.records import (GROUP_BOX, INFO_VALUES, KD_NODE, MATERIAL_COUNT, PRIM_TYPE_GROUP,
                                PRIM_TYPE_TRIANGLE, PRIMITIVE_INFO, TRANSMIT, TRI_COEFFICIENTS,
                                TRIANGLE)
from rchal.spec.registers import (AST, CONFIG, ERR_LIST, ERR_MEMORY, ERR_NODE, ERR_PRIMITIVE,
                                  ERR_REGISTER, ERR_SATURATED, ERR_WATCHDOG, LIGHT, MATERIAL,
                                  SIMX_ERRORS)
from .abi import (G, GB_ROOT, LEAF_AXIS, LEAF_COEF, LEAF_COLS, LEAF_PRIM, L_ATT_ON, L_TYPE,
                  LIGHT_COLS, LIGHT_COLUMNS, MAT_COLS, TRI_FLAG_BITS)
from .memory import DeviceMemory
from .regfile import RegisterFile

MAX_SCAN_STEPS = 1 << 24
SCAN_STACK = 1 << 16
MAX_GROUPS = 64


class MalformedImage(Exception):
    """The memory image cannot be rendered: ``code`` is a SIMX error code."""

    def __init__(self, code: int, address: int, what: str) -> None:
        super().__init__(f"{SIMX_ERRORS.get(code, '?')}: {what} (address/index {address:#x})")
        self.code = code
        self.address = address


@njit(cache=True)
def scan_tree(words, node_w, list_w, prim_w, root, max_steps, visited, prim_used, mark, out):
    """Walk a tree from ``root``; out = [max node, max list end, max prim, error, bad index, steps].

    ``*_w`` are the DWORD indices of the buffers in ``words``; ``visited`` (one byte per
    possible node) and ``prim_used`` (per possible primitive) hold ``mark`` where this scan
    has been (a byte other than ``mark`` is an earlier scan's or none). Errors are reported
    in ``out[3]`` (a SIMX error code) and ``out[4]``.
    """
    n_words = words.shape[0]
    stack = np.empty(SCAN_STACK, dtype=np.int64)
    sp = 0
    stack[sp] = root
    sp += 1
    while sp > 0:
        sp -= 1
        n = stack[sp]
        out[5] += 1
        if out[5] > max_steps:
            out[3] = ERR_WATCHDOG
            out[4] = n
            return
        if n < 0 or n >= visited.shape[0] or node_w + 2 * n + 1 >= n_words:
            out[3] = ERR_NODE
            out[4] = n
            return
        if visited[n] == mark:
            out[3] = ERR_NODE
            out[4] = n
            return
        visited[n] = mark
        w = node_w + 2 * n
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
            out[5] += number
            if out[5] > max_steps:
                out[3] = ERR_WATCHDOG
                out[4] = n
                return
            for e in range(number):
                p = np.int64(words[lw + e])
                if p >= prim_used.shape[0] or prim_w + 8 * p + 8 > n_words:
                    out[3] = ERR_PRIMITIVE
                    out[4] = p
                    return
                prim_used[p] = mark
                if p > out[2]:
                    out[2] = p
        elif axis < 3:
            if sp + 2 > stack.shape[0]:
                out[3] = ERR_NODE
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

    groups: np.ndarray        # (G, 7) float32: min(3), max(3), root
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
    used_materials: np.ndarray  # material names of the primitives the trees reference
    transmit: np.ndarray      # (512, 3) float32 shadow transmittance per material
    _typed: dict = field(default_factory=dict, repr=False)

    def kernel_tuple(self, dtype) -> tuple:
        """The arrays the kernels take, floats as ``dtype`` (float32: f24, float64: f64)."""
        dtype = np.dtype(dtype)
        t = self._typed.get(dtype)
        if t is None:
            def f(a):
                return np.ascontiguousarray(a, dtype=dtype)
            itype = np.int32 if dtype.itemsize == 4 else np.int64
            node_f = np.zeros((self.node_split.size, 2), dtype=dtype)
            node_f[:, 0] = self.node_split
            node_i = node_f.view(itype)
            node_i[:, 1] = (self.node_index << 3) | self.node_axis
            tri = np.concatenate([self.tri, self.tri_axis[:, None].astype(np.float32)], axis=1)
            # the records in leaf order (abi.G_LEAF_F): a leaf's triangles are contiguous
            # (list entries outside every leaf, such as the group entries, may name anything:
            # the kernels never read them)
            # (each triangle's leaf record is built once, then the list's rows taken whole)
            src = np.where(self.lists < self.tri.shape[0], self.lists, 0)
            if self.tri.shape[0]:
                rec_f = np.empty((self.tri.shape[0], LEAF_COLS), dtype=dtype)
                rec_f[:, LEAF_COEF:LEAF_COEF + len(TRI_COEFFICIENTS)] = self.tri
                rec_f.view(itype)[:, LEAF_AXIS] = self.tri_axis
                leaf_f = np.take(rec_f, src, axis=0)
            else:
                leaf_f = np.zeros((self.lists.size, LEAF_COLS), dtype=dtype)
            leaf_i = leaf_f.view(itype)
            leaf_i[:, LEAF_PRIM] = self.lists
            t = G.tuple_of(GROUPS=f(self.groups), NODE_F=node_f, NODE_I=node_i,
                           LISTS=self.lists.astype(np.int32), TRI=f(tri), TRI_MAT=self.tri_mat,
                           TRI_FLAGS=self.tri_flags, INFO_N=f(self.info_n), INFO_UV=f(self.info_uv),
                           INFO_LOD=f(self.info_lod), LEAF_F=leaf_f, LEAF_I=leaf_i,
                           NODES_F=node_f.reshape(-1), NODES_I=node_i.reshape(-1))
            self._typed[dtype] = t
        return t


class SceneDecoder:
    """Decodes the geometry of a frame, caching each region until memory under it changes."""

    def __init__(self, mem: DeviceMemory) -> None:
        self.mem = mem
        self._cache: dict[str, tuple[tuple, np.ndarray, object]] = {}  # (key, raw bytes, value)
        self._last: tuple | None = None   # (key, extents, SceneArrays)
        self.scans = 0
        self._marks: tuple[np.ndarray, np.ndarray] | None = None  # (visited, prim_used)
        self._mark = 0

    def _scan_marks(self) -> tuple[np.ndarray, np.ndarray, int]:
        """scan_tree's ``visited`` and ``prim_used`` arrays (one byte per node and per
        primitive that device memory could hold) and this scan's mark.

        The arrays are kept and each scan marks with the next byte value, so that a scan
        does not first clear them: allocated fresh per scan, they were memory the heap
        handed back zeroed byte by byte, a share of every frame of a dynamic scene
        (docs/performance.md). After 255 scans they are allocated again, zero."""
        nw = self.mem.words.size
        if self._marks is None or self._mark == 255:
            self._marks = (np.zeros(nw // 2, dtype=np.uint8), np.zeros(nw // 8, dtype=np.uint8))
            self._mark = 0
        self._mark += 1
        return self._marks[0], self._marks[1], self._mark

    def _unchanged(self, name: str, addr: int, nbytes: int) -> bool:
        """True when [addr, addr + nbytes) still holds the bytes region ``name`` came from.

        The page generations are the quick test; when they moved, the bytes are compared
        with the copy kept at decode time: a write elsewhere in a shared 64 KiB page (the
        device's own framebuffer next to the node records, a host rewriting identical
        records) must not cost a re-decode and a tree walk per frame.
        """
        hit = self._cache.get(name)
        if hit is None or hit[0][:2] != (addr, nbytes):
            return False
        gen = self.mem.generation_of(addr, nbytes)
        if hit[0][2] == gen:
            return True
        if np.array_equal(self.mem.read(addr, nbytes), hit[1]):
            self._cache[name] = ((addr, nbytes, gen), hit[1], hit[2])
            return True
        return False

    def _cached(self, name: str, addr: int, nbytes: int, decode):
        """The value ``decode(bytes)`` of the region, decoded again only when its bytes changed.
        ``decode`` gets the kept copy of the bytes, read-only: a value that is a view of it
        cannot be written, and whatever it makes is its own."""
        if self._unchanged(name, addr, nbytes):
            return self._cache[name][2]
        raw = np.array(self.mem.read(addr, nbytes))
        raw.flags.writeable = False
        value = decode(raw)
        self._cache[name] = ((addr, nbytes, self.mem.generation_of(addr, nbytes)), raw, value)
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
        if n < 1 or n > MAX_GROUPS:
            raise MalformedImage(ERR_REGISTER, AST.addr("def_list_num"),
                                 f"def_list_num = {n}, expected 1..{MAX_GROUPS}")
        for g in range(1, n):
            la = cfg["list"] + 4 * (int(ast["def_list_addr"]) + g)
            self._check(la, 4, "group list entry")
            p = int(self.mem.words[la // 4])
            pa = cfg["primitive"] + 32 * p
            if pa % 4 or not self.mem.in_range(pa, 32):
                raise MalformedImage(ERR_PRIMITIVE, p, "group box primitive outside device memory")
            rec = GROUP_BOX.unpack(np.array(self.mem.read(pa, 32)).view(np.uint32))
            if int(rec["type"][0]) != PRIM_TYPE_GROUP:
                raise MalformedImage(ERR_PRIMITIVE, p, "group list entry does not reference a group box")
            rows.append([rec["min_x"][0], rec["min_y"][0], rec["min_z"][0], rec["max_x"][0],
                         rec["max_y"][0], rec["max_z"][0], rec["root"][0]])
        return np.array(rows, dtype=np.float64)

    def decode(self, regs: RegisterFile) -> SceneArrays:
        cfg = CONFIG.unpack(regs.block_words(CONFIG))
        for k in ("node", "list", "primitive", "primitive_info", "transmit"):
            if cfg[k] % 4 or cfg[k] >= self.mem.size:
                raise MalformedImage(ERR_MEMORY, cfg[k], f"CONFIG.{k} outside device memory")
        self._check(cfg["transmit"], 8 * MATERIAL_COUNT, "transmit records")
        groups = self.groups(regs, cfg)
        key = (tuple(int(cfg[k]) for k in ("node", "list", "primitive", "primitive_info",
                                            "transmit")), groups.tobytes())
        transmit = self._cached("transmit", cfg["transmit"], 8 * MATERIAL_COUNT, _decode_transmit)
        if self._last is not None and self._last[0] == key and all(
                self._unchanged(name, a, n) for name, (a, n) in zip(_WALKED, self._last[1])):
            scene = self._last[2]
            scene.transmit = transmit
            return scene
        self.scans += 1
        out = np.array([-1, 0, -1, 0, 0, 0], dtype=np.int64)
        words = self.mem.words
        visited, prim_used, mark = self._scan_marks()
        for root in groups[:, GB_ROOT]:
            scan_tree(words, cfg["node"] // 4, cfg["list"] // 4, cfg["primitive"] // 4,
                      int(root), MAX_SCAN_STEPS, visited, prim_used, mark, out)
            if out[3]:
                raise MalformedImage(int(out[3]), int(out[4]), "while walking the kd tree")
        n_nodes, n_list, n_prim = int(out[0]) + 1, int(out[1]), int(out[2]) + 1
        self._check(cfg["primitive_info"], 64 * n_prim, "primitive info")
        extents = ((cfg["node"], 8 * n_nodes), (cfg["list"], 4 * n_list),
                   (cfg["primitive"], 32 * n_prim), (cfg["primitive_info"], 64 * n_prim))
        nodes = self._cached("node", cfg["node"], 8 * n_nodes, _decode_nodes)
        lists = self._cached("list", cfg["list"], 4 * n_list,
                             lambda b: b.view(np.uint32).astype(np.int64))
        tris = self._cached("primitive", cfg["primitive"], 32 * n_prim, _decode_triangles)
        info = self._cached("primitive_info", cfg["primitive_info"], 64 * n_prim, _decode_info)
        used = np.flatnonzero(prim_used[:n_prim] == mark)
        used_mats = _validate_used(used, tris, info)
        scene = SceneArrays(groups.astype(np.float32), *nodes, lists, *tris[:4], *info[:3],
                            used_materials=used_mats, transmit=transmit)
        self._last = (key, extents, scene)
        return scene


_WALKED = ("node", "list", "primitive", "primitive_info")
"""The regions the tree walk reads (cache names of SceneDecoder._cached, in extent order)."""


def _validate_used(used: np.ndarray, tris, info) -> np.ndarray:
    """Checks on the primitives the trees reference (``used``: their numbers, ascending and
    distinct); returns their material names.

    The arrays are tested whole first, without gathering the used rows (the usual frame
    references every primitive decoded: ``used`` is 0..P-1; the saturation test is one
    reduction, the largest magnitude of any field); the first bad primitive is looked for
    among the used ones only when a test fails."""
    coef_raw, axis, mat, _flags, ptype = tris[4], tris[1], tris[2], tris[3], tris[5]
    whole = used.size == mat.size

    def first_bad(bad_of) -> int | None:
        """The first used primitive ``bad_of(rows)`` marks (rows: the arrays' row selection)."""
        if not bad_of(slice(None)).any():
            return None
        bad = used[bad_of(slice(None) if whole else used)]
        return int(bad[0]) if bad.size else None

    p = first_bad(lambda rows: ptype[rows] != PRIM_TYPE_TRIANGLE)
    if p is not None:
        raise MalformedImage(ERR_PRIMITIVE, p, "a leaf references a primitive that is not a triangle")
    p = first_bad(lambda rows: axis[rows] > 2)
    if p is not None:
        raise MalformedImage(ERR_PRIMITIVE, p, "triangle with projection axis 3")
    p = first_bad(lambda rows: mat[rows] >= MATERIAL_COUNT)
    if p is not None:
        raise MalformedImage(ERR_PRIMITIVE, p, f"material name {int(mat[p])} above 511")
    for raw in (coef_raw, info[3]):
        # no field of any record at the saturated magnitude (the largest there is) is no
        # used one: one reduction, where a test of every row is a slow reduction per row
        if raw.size == 0 or (raw & F24_MAX_MAG).max() < F24_MAX_MAG:
            continue
        sat = ((raw[used] & F24_MAX_MAG) == F24_MAX_MAG).any(axis=1)
        if sat.any():
            p = int(used[np.flatnonzero(sat)[0]])
            raise MalformedImage(ERR_SATURATED, p, "saturated f24 value in a primitive record")
    names = mat if whole else mat[used]
    return np.flatnonzero(np.bincount(names, minlength=MATERIAL_COUNT)).astype(np.int64)


def _decode_nodes(b: np.ndarray):
    f = KD_NODE.unpack(b.view(np.uint32))
    axis = f["axis"].astype(np.int32)
    split = np.where(axis < 3, f24_decode_array(f["number"]), f["number"].astype(np.float32))
    return split.astype(np.float32), f["index"].astype(np.int64), axis


def _decode_triangles(b: np.ndarray):
    w = b.view(np.uint32)
    raw = TRIANGLE.raw_run(w, TRI_COEFFICIENTS)
    flags = sum(TRIANGLE.raw(w, name) << bit for bit, name in enumerate(TRI_FLAG_BITS))
    return (np.ascontiguousarray(f24_decode_array(raw)), TRIANGLE.raw(w, "axis").astype(np.int32),
            TRIANGLE.raw(w, "mat_index").astype(np.int32), flags.astype(np.int32), raw,
            TRIANGLE.raw(w, "type"))


def _decode_info(b: np.ndarray):
    w = b.view(np.uint32)
    raw = PRIMITIVE_INFO.raw_run(w, INFO_VALUES)
    # decoded a column group at a time: each comes out contiguous, with no copy after
    return f24_decode_array(raw[:, :9]), f24_decode_array(raw[:, 9:15]), f24_decode_array(raw[:, 15]), raw


def _decode_transmit(b: np.ndarray) -> np.ndarray:
    f = TRANSMIT.unpack(b.view(np.uint32))
    return np.ascontiguousarray(np.stack([f16_decode_array(f[c]) for c in "rgb"], axis=1),
                                dtype=np.float32)


def decode_materials(regs: RegisterFile) -> tuple[np.ndarray, np.ndarray]:
    """(512, MAT_COLS) float32 material values and (512, 2) uint32 texture / normal words."""
    s = MATERIAL.base // 4
    w = regs.words[s:s + MATERIAL.count * MATERIAL.stride // 4].reshape(MATERIAL.count, -1)
    vals = f24_decode_array(w[:, :MAT_COLS])
    return np.ascontiguousarray(vals), np.ascontiguousarray(w[:, MAT_COLS:MAT_COLS + 2])


def decode_lights(regs: RegisterFile, count: int) -> np.ndarray:
    """(count, LIGHT_COLS) float32 light values: the f24 values, type, attenuation on."""
    s = LIGHT.base // 4
    w = regs.words[s:s + LIGHT.count * LIGHT.stride // 4].reshape(LIGHT.count, -1)[:count]
    out = np.zeros((count, LIGHT_COLS), dtype=np.float32)
    out[:, :L_TYPE] = f24_decode_array(w[:, :L_TYPE])
    for col in (L_TYPE, L_ATT_ON):
        f = LIGHT.field(LIGHT_COLUMNS[col])
        out[:, col] = (w[:, f.word] & f.mask) >> f.lsb
    return out

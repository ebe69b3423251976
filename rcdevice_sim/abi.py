"""The interface of the device kernels: the layout of every flat array and tuple they share.

The frame kernel (pipeline.py) and its units (units/*) take flat numpy arrays and tuples of
arrays; the host side (device.py, frameparams.py, scene.py, texcache.py) fills them. Each
layout is declared here once, as an ordered list of named slots with their widths, and
everything else imports its names from here, so a new parameter is one line below.
Why module-level integers and not numba records or structrefs: numba folds a global int
into the kernels as a literal, so ``fp[FP_TMIN]`` compiles to the very load ``fp[4]`` would,
costs nothing in time or compile time and keeps one array argument per layout (each array
argument of a numba call is a dozen machine words to pass).

Each ``Layout(prefix, size_name, fields)`` exports ``prefix + NAME`` (the slot's first
index) for every field and ``size_name`` (the array's length) as constants of this module.
A field is ``(NAME, width, doc)`` or ``(NAME, sources, doc)``: ``sources`` names the values
that fill the slot (register fields of rchal.spec, in order), so a host-side builder fills
the array by name from a mapping (``Layout.pack``) and the slot's width is the number of
its sources. Datasheet facts (register field names and orders, the ray kinds of REPORT,
the SIMX unit bits and error codes) come from rchal.spec; this module only lays them out.
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from rchal.spec.records import FRAME_F32_VALUES, LIGHT_F32_VALUES, MATERIAL_F32_VALUES, \
    TRI_COEFFICIENTS
from rchal.spec.registers import RAY_KINDS, SIMX_UNITS


class Layout:
    """Named slots of one flat array (or tuple): each field's first index and width."""

    def __init__(self, prefix: str, size_name: str,
                 fields: tuple[tuple[str, int | tuple[str, ...], str], ...]) -> None:
        self.prefix = prefix
        self.size_name = size_name
        self.offsets: dict[str, int] = {}
        self.widths: dict[str, int] = {}
        self.sources: dict[str, tuple[str, ...]] = {}
        self.docs: dict[str, str] = {}
        offset = 0
        for name, spec, doc in fields:
            if name in self.offsets:
                raise ValueError(f"layout {prefix}*: field {name!r} declared twice")
            width = len(spec) if isinstance(spec, tuple) else int(spec)
            if width < 1:
                raise ValueError(f"layout {prefix}*: field {name!r} of width {width}: expected >= 1")
            self.offsets[name], self.widths[name], self.docs[name] = offset, width, doc
            if isinstance(spec, tuple):
                self.sources[name] = spec
            offset += width
        self.size = offset

    def constants(self) -> dict[str, int]:
        """{prefix + NAME: first index} of every field and {size_name: size}."""
        out = {self.prefix + name: off for name, off in self.offsets.items()}
        out[self.size_name] = self.size
        return out

    def column_sources(self) -> tuple[str, ...]:
        """The source names of every column in order (every field must have sources)."""
        missing = [n for n in self.offsets if n not in self.sources]
        if missing:
            raise ValueError(f"layout {self.prefix}*: fields {missing} have no source names")
        return tuple(s for n in self.offsets for s in self.sources[n])

    def tuple_of(self, **slots) -> tuple:
        """The tuple of the layout's slots (each of width 1) in order, from their names."""
        if set(slots) != set(self.offsets):
            raise ValueError(f"layout {self.prefix}*: slots {sorted(set(self.offsets) - set(slots))} "
                             f"missing, {sorted(set(slots) - set(self.offsets))} unknown")
        return tuple(slots[name] for name in self.offsets)

    def pack(self, dtype, values: Mapping[str, object], **computed) -> np.ndarray:
        """The (size,) array of ``dtype``: a field with sources from ``values`` by name, every
        other field from ``computed`` (a scalar or a sequence of its width)."""
        out = np.zeros(self.size, dtype=dtype)
        unknown = sorted(set(computed) - set(self.offsets))
        if unknown:
            raise ValueError(f"layout {self.prefix}*: no fields {unknown}")
        for name, off in self.offsets.items():
            w = self.widths[name]
            if name in self.sources:
                missing = [s for s in self.sources[name] if s not in values]
                if missing:
                    raise ValueError(f"layout {self.prefix}{name}: values {missing} not given")
                out[off:off + w] = [values[s] for s in self.sources[name]]
            elif name in computed:
                out[off:off + w] = computed[name]
            else:
                raise ValueError(f"layout {self.prefix}{name}: computed value not given")
        return out


def _rgb(base: str) -> tuple[str, str, str]:
    return tuple(f"{base}_{c}" for c in "rgb")


def _xyz(base: str) -> tuple[str, str, str]:
    return tuple(f"{base}_{c}" for c in "xyz")


# -- the frame parameters (pipeline.render_frame's cam, fp, ip) -----------------------------

CAM = Layout("CAM_", "N_CAM", (
    ("EYE", _xyz("eye"), "ray origin (OPTION)"),
    ("BASIS0", _xyz("basis0"), "right (OPTION)"),
    ("BASIS1", _xyz("basis1"), "row direction (OPTION)"),
    ("BASIS2", _xyz("basis2"), "backward (OPTION)"),
    ("DISTANCE", ("distance",), "eye to image plane (OPTION)"),
    ("PIXEL_SIZE", ("pixel_size_x", "pixel_size_y"), "CONTROL"),
    ("START", ("start_x", "start_y"), "the direction of pixel (0, 0) on the plane (CONTROL)"),
))
"""The camera vector, the variant's float type: the registers of ray generation (4.1)."""

FP = Layout("FP_", "N_FP", (
    ("BG", _rgb("background"), "background colour (CONTROL)"),
    ("THRESHOLD", ("threshold_weight",), "secondary-ray weight threshold (OPTION)"),
    ("TMIN", 1, "minimum hit distance: AST.min_dist, or the emulator's when 0"),
    ("CA_START", ("camera_atten_start",), "camera attenuation (OPTION)"),
    ("CA_END", ("camera_atten_end",), ""),
    ("CA_W", tuple(f"camera_atten_w{i}" for i in range(3)), ""),
    ("OFFSET", 1, "secondary-ray origin offset of the records' format (secondary.OFFSET_REL*)"),
    ("BARY_ERR", 1, "barycentric error bound of the records' format (traversal.BARY_ERR_*)"),
))
"""Float frame parameters, the variant's float type; the sources are the names of the
f24 registers and of the FRAME_F32 record alike (rchal.spec.records.FRAME_F32_VALUES)."""

IP = Layout("IP_", "N_IP", (
    ("W", 1, "width of the rendered grid"),
    ("H", 1, "height"),
    ("STRIDE", 1, "row stride of the target, in words"),
    ("SHADOW", ("shadow",), "OPTION"),
    ("COLOR_SHADOW", ("color_shadow",), "OPTION"),
    ("LOD", ("lod",), "OPTION"),
    ("NORMAL_MAP", ("normal_map",), "OPTION"),
    ("BOUNCE", ("ray_bounce",), "OPTION"),
    ("CAM_ATTEN", ("camera_atten",), "OPTION"),
    ("WATCHDOG", 1, "step limit per ray (SIMX.watchdog or the default)"),
    ("UNITS", 1, "SIMX_UNITS bits of the units the frame runs"),
    ("SHIFTS", 3, "bit positions of R, G, B in a framebuffer word"),
    ("ROW0", 1, "row of the full frame that the grid's row 0 is (SIMX.first_row, in samples with "
                "super sampling): primary rays of grid row y go through row ROW0 + y"),
))
"""Integer frame parameters (int64)."""

# -- the scene tuple (scene.SceneArrays.kernel_tuple) and its row layouts -------------------

G = Layout("G_", "N_GEO", (
    ("GROUPS", 1, "(G, GROUP_COLS) float: the top-level groups"),
    ("NODE_F", 1, "(M, 2) float: split, or primitive count of a leaf, in column 0"),
    ("NODE_I", 1, "node_f's memory as integers: column 1 = index << 3 | axis"),
    ("LISTS", 1, "(L,) int32 list entries"),
    ("TRI", 1, "(P, TRI_COLS) float: the Wald records"),
    ("TRI_MAT", 1, "(P,) int32 material names"),
    ("TRI_FLAGS", 1, "(P,) int32 FLAG_* bits"),
    ("INFO_N", 1, "(P, 9) float: vertex normals (or T, B, N_t)"),
    ("INFO_UV", 1, "(P, 6) float: texture coordinates"),
    ("INFO_LOD", 1, "(P,) float: LOD base"),
    ("LEAF_F", 1, "(L, LEAF_COLS) float: the record of every list entry, in leaf order"),
    ("LEAF_I", 1, "leaf_f's memory as integers (int32 for float32, int64 for float64)"),
    ("NODES_F", 1, "node_f flattened (2M,)"),
    ("NODES_I", 1, "node_i flattened (2M,)"),
))
"""The slots of the scene tuple."""

GB = Layout("GB_", "GROUP_COLS", (
    ("MIN", 3, "box minimum"),
    ("MAX", 3, "box maximum"),
    ("ROOT", 1, "root node of the group's tree"),
))
"""Columns of a group row."""

TRI = Layout("TRI_", "TRI_COLS", (
    ("COEF", TRI_COEFFICIENTS, "the Wald coefficients"),
    ("AXIS", 1, "projection axis"),
))
"""Columns of a triangle row (G_TRI)."""

LEAF = Layout("LEAF_", "LEAF_COLS", (
    ("COEF", TRI_COEFFICIENTS, "the Wald coefficients of the entry's triangle"),
    ("AXIS", 1, "projection axis (integer bits, G_LEAF_I)"),
    ("PRIM", 1, "primitive index (integer bits, G_LEAF_I)"),
))
"""Columns of a leaf-order record (G_LEAF_F / G_LEAF_I)."""

TRI_FLAG_BITS = ("transmittance_shadow", "texture_only", "texture_alpha_shadow")
"""The G_TRI_FLAGS bits: bit k holds the triangle record's field TRI_FLAG_BITS[k]."""
FLAG_TRANSMITTANCE_SHADOW, FLAG_TEXTURE_ONLY, FLAG_TEXTURE_ALPHA_SHADOW = \
    (1 << k for k in range(len(TRI_FLAG_BITS)))

# -- the shade tuple and its tables ---------------------------------------------------------

SH = Layout("SH_", "N_SHADE", (
    ("MATERIALS", 1, "(512, MAT_COLS) float"),
    ("LIGHTS", 1, "(lights, LIGHT_COLS) float"),
    ("TRANSMIT", 1, "(512, 3) float: shadow transmittance per material"),
    ("TEX_TABLE", 1, "(512, N_SLOTS, TT_COLS) int64: the textures of each material"),
    ("TEX_DATA", 1, "(N, 4) uint8: the frame's texels, RGBA"),
))
"""The slots of the shade tuple."""

M = Layout("M_", "MAT_COLS", (
    ("AMB", _rgb("ambient"), ""),
    ("DIFF", _rgb("diffuse"), ""),
    ("SPEC", _rgb("specular"), ""),
    ("LEVEL", ("specular_level",), ""),
    ("EXP", ("specular_exponent",), ""),
    ("REFL", ("reflectance",), ""),
    ("TRANS", ("transmittance",), "grey shadow transmittance and refraction weight"),
    ("RIDX", ("refraction_index",), ""),
))
"""Columns of a material row: the f24 fields of a MATERIAL slot in register order."""

L = Layout("L_", "LIGHT_COLS", (
    ("POS", _xyz("position"), ""),
    ("DIR", _xyz("direction"), ""),
    ("COS_IN", ("cos_in",), ""),
    ("COS_OUT", ("cos_out",), ""),
    ("FALLOFF", ("falloff",), ""),
    ("AMB", _rgb("ambient"), ""),
    ("DIFF", _rgb("diffuse"), ""),
    ("SPEC", _rgb("specular"), ""),
    ("ATT_START", ("atten_start",), ""),
    ("ATT_END", ("atten_end",), ""),
    ("ATT_W", tuple(f"atten_w{i}" for i in range(3)), ""),
    ("TYPE", ("type",), "TYPE_*"),
    ("ATT_ON", ("atten_enable",), ""),
))
"""Columns of a light row: the f24 fields of a LIGHT slot in register order (columns
0 .. L_TYPE - 1), then its type and attenuation switch."""
TYPE_POINT, TYPE_DIRECTIONAL, TYPE_SPOT = 0, 1, 2
"""Values of L_TYPE (LIGHT.type)."""

SLOT = Layout("SLOT_", "N_SLOTS", (
    ("DIFFUSE", 1, "the diffuse texture (MATERIAL.texture_*)"),
    ("NORMAL", 1, "the normal map (MATERIAL.normal_*)"),
))
"""The texture slots of a material (the middle axis of SH_TEX_TABLE)."""

MAX_LEVELS = 8
"""Mip levels a texture table row can address."""
TT = Layout("TT_", "TT_COLS", (
    ("ENABLE", 1, "1: the slot has a texture"),
    ("LOGW", 1, "log2 width"),
    ("LOGH", 1, "log2 height"),
    ("MAXLEVEL", 1, "last decoded mip level"),
    ("REPEAT_U", 1, ""),
    ("REPEAT_V", 1, ""),
    ("MIRROR_U", 1, "mirrored repeat (only with repeat)"),
    ("MIRROR_V", 1, ""),
    ("MIPMAP", 1, "the texture word's mipmap bit"),
    ("OFF", MAX_LEVELS, "first texel of each level in SH_TEX_DATA"),
))
"""Columns of a texture table row (texcache.TextureCache.frame_tables)."""

# -- the counters of a tile -----------------------------------------------------------------

KIND = Layout("KIND_", "N_KINDS", tuple((k.upper(), 1, "") for k in RAY_KINDS))
"""Ray kinds, by REPORT.ray_count index (rchal.spec.registers.RAY_KINDS)."""

C = Layout("C_", "N_COUNTERS", (
    ("NODES", 1, "kd-node steps (SIMX.node_visits)"),
    ("TRIS", 1, "triangle tests (SIMX.triangle_tests)"),
    ("TEXELS", 1, "texel reads (SIMX.texel_fetches)"),
    ("RAY", len(RAY_KINDS), "rays by kind: C_RAY + KIND_* (REPORT.ray_count_*)"),
    ("PIXELS", 1, "pixels written"),
    ("ERR", 1, "the tile's first SIMX error code"),
    ("ERR_ADDR", 1, "the pixel (y * width + x) that raised it"),
    ("NAN", 1, "pixels with a non-finite colour"),
))
"""Counters of one tile (int64); the device sums them over the tiles."""

# -- per-tile scratch of the pipeline -------------------------------------------------------

V = Layout("V_", "N_V", tuple((name, 1, doc) for name, doc in (
    ("O", "ray origin"), ("D", "ray direction"), ("INV", "its reciprocal"), ("P", "hit point"),
    ("N", "shading normal"), ("L", "towards the light"), ("LINV", "its reciprocal"),
    ("SO", "shadow-ray origin"), ("AD", "ambient + diffuse sum"), ("S", "specular sum"),
    ("TAU", "shadow transmittance"), ("COL", "pixel colour"), ("W", "ray weight"),
    ("REFL", "reflection colour"), ("REFR", "refraction colour"), ("UV", "texture coordinate"),
    ("AMB", "surface ambient"), ("DIFF", "surface diffuse"), ("RO", "reflection origin"),
    ("RD", "reflection direction"), ("RW", "reflection weight"), ("TO", "refraction origin"),
    ("TD", "refraction direction"), ("TW", "refraction weight"))))
"""Rows of the (N_V, 3) scratch vectors of a tile."""

S = Layout("S_", "SF_COLS", (
    ("O", 3, "origin"), ("D", 3, "direction"), ("W", 3, "weight"), ("T", 1, "path length"),
))
"""Float columns of a deferred ray on the per-pixel stack (units/secondary)."""
SI = Layout("SI_", "SI_COLS", (
    ("DEPTH", 1, ""), ("EXCLUDE", 1, "the primitive it starts from"), ("KIND", 1, "KIND_*"),
))
"""Integer columns of a deferred ray."""

ALL_UNITS = sum(SIMX_UNITS)
"""Every SIMX_UNITS bit: the full pipeline (SIMX.force_full)."""

LAYOUTS = (CAM, FP, IP, G, GB, TRI, LEAF, SH, M, L, SLOT, TT, KIND, C, V, S, SI)
for _layout in LAYOUTS:
    _clash = sorted(set(_layout.constants()) & set(globals()))
    if _clash:
        raise ValueError(f"layout {_layout.prefix}*: names {_clash} already defined")
    globals().update(_layout.constants())

CAMERA_VALUES = CAM.column_sources()
"""The FRAME_F32 / register names of the camera vector's values, in order."""
if CAMERA_VALUES != FRAME_F32_VALUES[:len(CAMERA_VALUES)]:
    raise ValueError("CAM: expected the leading values of FRAME_F32 in their order")
MATERIAL_COLUMNS = M.column_sources()
"""The MATERIAL field of each material column."""
LIGHT_COLUMNS = L.column_sources()
"""The LIGHT field of each light column."""
if MATERIAL_COLUMNS != MATERIAL_F32_VALUES[:M.size]:
    raise ValueError("M: expected the f24 fields of MATERIAL in register order")
if LIGHT_COLUMNS[:L.offsets["TYPE"]] != LIGHT_F32_VALUES:
    raise ValueError("L: expected the f24 fields of LIGHT in register order")

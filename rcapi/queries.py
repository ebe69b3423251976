"""Queries (API.md 10): rcGetError, rcGetErrorReason, rcGetString, rcGetPointerv and rcGetBooleanv /
rcGetIntegerv / rcGetFloatv / rcGetFixedv.

Every pname has a kind that decides the conversions of API.md 10.1: "int" (names, enums,
counts, booleans) is returned as is by every getter, Fixed included (the vendor does not
scale integers by 65536); "float", "color" and "matrix" are float values: Integer rounds
(colours: trunc(255 c), negative -> 0), Fixed is trunc(value * 65536). Matrix queries
return the current matrix (DESIGN 5; the vendor returns a stack slot). The vendor's answers
are switches of the profile (rcapi.compat): matrix_query, clear_value_query,
current_color_query.
"""
from __future__ import annotations

import numpy as np

from rcddk.scene import programmed_min_dist

from . import args, constants as C
from .arrays import KINDS
from .constants import (RC_BOARDS, RC_COMPAT_PROFILE, RC_EXTENSIONS, RC_PRECISION_SIMX, RC_RENDERER,
                        RC_VENDOR, RC_VERSION)
from .entry import api
from .errors import constant_name, invalid_enum
from .matrices import MAX_STACK_DEPTH, PALETTE_SIZE, to_gl
from .options import cap_state

STRINGS = {RC_VENDOR: "Siliconarts Inc.", RC_RENDERER: "RayCore", RC_VERSION: "RayCore API 1.0",
           RC_EXTENSIONS: ""}
PRECISION_EXTENSION = "RC_SIMX_precision"
"""Listed in RC_EXTENSIONS unless the device is a real board: rcGetString(RC_PRECISION_SIMX)
then names the active precision variant of the device model."""

CONSTANT_INTS = {
    C.RC_MAX_LIGHTS: (8,), C.RC_MAX_MODELVIEW_STACK_DEPTH: (MAX_STACK_DEPTH,),
    C.RC_MAX_PROJECTION_STACK_DEPTH: (MAX_STACK_DEPTH,), C.RC_MAX_TEXTURE_STACK_DEPTH: (MAX_STACK_DEPTH,),
    C.RC_MAX_PALETTE_MATRICES_OES: (PALETTE_SIZE,), C.RC_MAX_VERTEX_UNITS_OES: (128,),
    C.RC_MAX_TEXTURE_SIZE: (1024,), C.RC_MAX_TEXTURE_UNITS: (1,), C.RC_MAX_THRESHOLD_LEVELS: (10,),
    C.RC_MAX_VIEWPORT_DIMS: (2048, 2048), C.RC_ACTIVE_TEXTURE: (C.RC_TEXTURE0,),
    C.RC_CLIENT_ACTIVE_TEXTURE: (C.RC_TEXTURE0,), C.RC_CULL_FACE_MODE: (C.RC_BACK,),
    C.RC_MULTISAMPLE: (1,),
}
ZERO_NAMES = """ALIASED_POINT_SIZE_RANGE ALIASED_LINE_WIDTH_RANGE ALPHA_BITS ALPHA_TEST ALPHA_TEST_FUNC
ALPHA_TEST_REF BLEND BLEND_DST BLEND_SRC BLUE_BITS CLIP_PLANE0 CLIP_PLANE1 CLIP_PLANE2 CLIP_PLANE3
CLIP_PLANE4 CLIP_PLANE5 COLOR_LOGIC_OP COLOR_MATERIAL COLOR_WRITEMASK COMPRESSED_TEXTURE_FORMATS
CULL_FACE CURRENT_TEXTURE_COORDS DEPTH_CLEAR_VALUE DEPTH_BITS DEPTH_FUNC DEPTH_TEST DEPTH_RANGE
DEPTH_WRITEMASK DITHER FOG FOG_COLOR FOG_DENSITY FOG_END FOG_HINT FOG_MODE FOG_START FRONT_FACE
GREEN_BITS IMPLEMENTATION_COLOR_READ_FORMAT_OES IMPLEMENTATION_COLOR_READ_TYPE_OES
LIGHT_MODEL_AMBIENT LIGHT_MODEL_TWO_SIDE LINE_SMOOTH LINE_SMOOTH_HINT LINE_WIDTH LOGIC_OP_MODE
MAX_CLIP_PLANES NORMALIZE NUM_COMPRESSED_TEXTURE_FORMATS PACK_ALIGNMENT
PERSPECTIVE_CORRECTION_HINT POINT_DISTANCE_ATTENUATION POINT_FADE_THRESHOLD_SIZE POINT_SIZE
POINT_SIZE_ARRAY_BUFFER_BINDING_OES POINT_SIZE_ARRAY_OES POINT_SIZE_ARRAY_STRIDE_OES
POINT_SIZE_ARRAY_TYPE_OES POINT_SIZE_MAX POINT_SIZE_MIN POINT_SMOOTH POINT_SMOOTH_HINT
POINT_SPRITE_OES POLYGON_OFFSET_FACTOR POLYGON_OFFSET_FILL POLYGON_OFFSET_UNITS RED_BITS
RESCALE_NORMAL SAMPLE_ALPHA_TO_COVERAGE SAMPLE_ALPHA_TO_ONE SAMPLE_BUFFERS SAMPLE_COVERAGE
SAMPLE_COVERAGE_INVERT SAMPLE_COVERAGE_VALUE SAMPLES SHADE_MODEL SCISSOR_BOX SCISSOR_TEST
SMOOTH_LINE_WIDTH_RANGE SMOOTH_POINT_SIZE_RANGE STENCIL_BITS STENCIL_CLEAR_VALUE STENCIL_FAIL
STENCIL_FUNC STENCIL_PASS_DEPTH_FAIL STENCIL_PASS_DEPTH_PASS STENCIL_REF STENCIL_TEST
STENCIL_VALUE_MASK STENCIL_WRITEMASK SUBPIXEL_BITS UNPACK_ALIGNMENT""".split()
ZERO_PNAMES = frozenset(getattr(C, "RC_" + n) for n in ZERO_NAMES)
NOT_BOOLEAN = frozenset((C.RC_DEPTH_BITS, C.RC_LINE_SMOOTH_HINT))  # INVALID_ENUM in rcGetBooleanv

# pnames of the array state: (array, attribute)
ARRAY_PNAMES = {}
for _arr, _prefix in ((C.RC_VERTEX_ARRAY, "VERTEX_ARRAY"), (C.RC_NORMAL_ARRAY, "NORMAL_ARRAY"),
                      (C.RC_COLOR_ARRAY, "COLOR_ARRAY"), (C.RC_TEXTURE_COORD_ARRAY, "TEXTURE_COORD_ARRAY"),
                      (C.RC_MATRIX_INDEX_ARRAY_OES, "MATRIX_INDEX_ARRAY"),
                      (C.RC_WEIGHT_ARRAY_OES, "WEIGHT_ARRAY")):
    _oes = "_OES" if _arr in (C.RC_MATRIX_INDEX_ARRAY_OES, C.RC_WEIGHT_ARRAY_OES) else ""
    for _attr in ("SIZE", "TYPE", "STRIDE", "BUFFER_BINDING"):
        _name = f"RC_{_prefix}_{_attr}{_oes}"
        if hasattr(C, _name):
            ARRAY_PNAMES[getattr(C, _name)] = (_arr, _attr)
POINTER_PNAMES = {C.RC_VERTEX_ARRAY_POINTER: C.RC_VERTEX_ARRAY, C.RC_NORMAL_ARRAY_POINTER: C.RC_NORMAL_ARRAY,
                  C.RC_COLOR_ARRAY_POINTER: C.RC_COLOR_ARRAY,
                  C.RC_TEXTURE_COORD_ARRAY_POINTER: C.RC_TEXTURE_COORD_ARRAY,
                  C.RC_MATRIX_INDEX_ARRAY_POINTER_OES: C.RC_MATRIX_INDEX_ARRAY_OES,
                  C.RC_WEIGHT_ARRAY_POINTER_OES: C.RC_WEIGHT_ARRAY_OES}
BOOL_CAPS = frozenset([*range(C.RC_LIGHT0, C.RC_LIGHT0 + 8), C.RC_LIGHTING, C.RC_TEXTURE_2D,
                       C.RC_TEXTURE_2D_NORMAL, C.RC_USE_COLOR_SHADOW, C.RC_USE_SHADOW,
                       C.RC_USE_TEXTURE_ALPHA_SHADOW, C.RC_USE_TEXTURE_ONLY,
                       C.RC_USE_TRANSMITTANCE_SHADOW, C.RC_MATRIX_PALETTE_OES, *KINDS])
MATRIX_PNAMES = {C.RC_MODELVIEW_MATRIX: C.RC_MODELVIEW, C.RC_PROJECTION_MATRIX: C.RC_PROJECTION,
                 C.RC_TEXTURE_MATRIX: C.RC_TEXTURE}
DEPTH_PNAMES = {C.RC_MODELVIEW_STACK_DEPTH: C.RC_MODELVIEW, C.RC_PROJECTION_STACK_DEPTH: C.RC_PROJECTION,
                C.RC_TEXTURE_STACK_DEPTH: C.RC_TEXTURE}


def state_values(ctx, pname: int) -> tuple[np.ndarray, str]:
    """(values, kind) of a pname; INVALID_ENUM for unknown ones."""
    if pname in CONSTANT_INTS:
        return np.array(CONSTANT_INTS[pname], dtype=np.float64), "int"
    if pname in BOOL_CAPS:
        state = cap_state(ctx, pname)
        assert state is not None, f"{pname}: in BOOL_CAPS, unknown to cap_state"
        return np.array([float(state)]), "int"
    if pname in ZERO_PNAMES:
        return np.zeros(1), "int"
    if pname in MATRIX_PNAMES:
        stack = ctx.matrices.stacks[MATRIX_PNAMES[pname]]
        return to_gl(stack.vendor_slot() if ctx.compat.has("matrix_query") else stack.top), "matrix"
    if pname in DEPTH_PNAMES:
        return np.array([float(ctx.matrices.stacks[DEPTH_PNAMES[pname]].depth)]), "int"
    if pname in ARRAY_PNAMES:
        which, attr = ARRAY_PNAMES[pname]
        a = ctx.arrays[which]
        v = {"SIZE": a.size, "TYPE": a.type, "STRIDE": a.effective_stride, "BUFFER_BINDING": a.buffer}[attr]
        return np.array([float(v)]), "int"
    m = ctx.materials
    table = {
        C.RC_ARRAY_BUFFER_BINDING: ((ctx.buffers.bound[C.RC_ARRAY_BUFFER],), "int"),
        C.RC_ELEMENT_ARRAY_BUFFER_BINDING: ((ctx.buffers.bound[C.RC_ELEMENT_ARRAY_BUFFER],), "int"),
        C.RC_COLOR_CLEAR_VALUE: (_clear_value(ctx), "color"),
        C.RC_CURRENT_COLOR: (_current_color(ctx), "color"),
        C.RC_CURRENT_AMBIENT: ((*m.cur.ambient, 1.0), "color"),
        C.RC_CURRENT_DIFFUSE: ((*m.cur.diffuse, 1.0), "color"),
        C.RC_CURRENT_SPECULAR: ((*m.cur.specular, 1.0), "color"),
        C.RC_CURRENT_NORMAL: ((0.0, 0.0, 1.0), "float"),
        C.RC_MATERIAL_BINDING: ((m.current,), "int"),
        C.RC_TEXTURE_BINDING_2D: ((ctx.textures.current.name,), "int"),
        C.RC_MATRIX_MODE: ((ctx.matrices.mode,), "int"),
        C.RC_VIEWPORT: (tuple(ctx.camera.viewport), "int"),
        C.RC_MIN_DISTANCE: ((programmed_min_dist(ctx.options.min_dist),), "float"),
        C.RC_BOARD_COUNT: ((0 if ctx.driver is None else ctx.driver.board_count,), "int"),
    }
    if pname in table:
        v, kind = table[pname]
        return np.array(v, dtype=np.float64), kind
    raise invalid_enum(f"state query pname {constant_name(pname)}")


def _clear_value(ctx) -> tuple:
    """r, g, b, a; the vendor's r, g, b, (untouched), a under the ``clear_value_query`` switch
    (``_out`` keeps the caller's params[3])."""
    r, g, b, a = ctx.options.clear_color
    return (r, g, b, 0.0, a) if ctx.compat.has("clear_value_query") else (r, g, b, a)


def _current_color(ctx) -> tuple:
    """The stored colour; under ``current_color_query`` a negative component reads -1 (the
    vendor's float answer; integers clamp it to 0 anyway)."""
    c = ctx.materials.color
    return tuple(-1.0 if v < 0 else v for v in c) if ctx.compat.has("current_color_query") else c


def _out(ctx, pname: int, params, result: np.ndarray):
    """``args.out``; the vendor's RC_COLOR_CLEAR_VALUE leaves params[3] as the caller had it."""
    if params is not None and pname == C.RC_COLOR_CLEAR_VALUE and ctx.compat.has("clear_value_query") \
            and np.asarray(params).size >= result.size:
        result[3] = np.asarray(params).ravel()[3]
    return args.out(params, result)


def _round(v: np.ndarray) -> np.ndarray:
    return np.floor(v + 0.5)


def as_int(v: np.ndarray, kind: str) -> np.ndarray:
    if kind == "color":
        v = np.maximum(np.trunc(255.0 * v), 0.0)
    elif kind != "int":
        v = _round(v)
    v = np.nan_to_num(v, nan=0.0)
    return np.clip(v, -2 ** 31, 2 ** 31 - 1).astype(np.int32)


def _pname(pname) -> int:
    return args.enum(pname, "pname")


def _keep(pname, params=None):
    return params


@api(on_error=_keep)
def rcGetBooleanv(ctx, pname, params=None):
    pname = _pname(pname)
    if pname in NOT_BOOLEAN:
        raise invalid_enum(f"pname {constant_name(pname)} is not accepted by rcGetBooleanv")
    v, _ = state_values(ctx, pname)
    return _out(ctx, pname, params, (v != 0).astype(np.uint8))


@api(on_error=_keep)
def rcGetIntegerv(ctx, pname, params=None):
    pname = _pname(pname)
    v, kind = state_values(ctx, pname)
    return _out(ctx, pname, params, as_int(v, kind))


@api(on_error=_keep)
def rcGetFloatv(ctx, pname, params=None):
    pname = _pname(pname)
    v, _ = state_values(ctx, pname)
    return _out(ctx, pname, params, v.astype(np.float32))


@api(on_error=_keep)
def rcGetFixedv(ctx, pname, params=None):
    pname = _pname(pname)
    v, kind = state_values(ctx, pname)
    return _out(ctx, pname, params, as_int(v, "int") if kind == "int" else args.to_fixed(v))


@api
def rcGetPointerv(ctx, pname):
    """The array's pointer: the Python buffer given, or for an array sourced from a buffer
    object a memoryview of its store from the offset; None for NULL."""
    pname = _pname(pname)
    if pname == C.RC_POINT_SIZE_ARRAY_POINTER_OES:
        return None
    if pname not in POINTER_PNAMES:
        raise invalid_enum(f"pointer pname {constant_name(pname)}")
    a = ctx.arrays[POINTER_PNAMES[pname]]
    if a.buffer:
        store = ctx.buffers.objects[a.buffer].store
        return None if store is None else memoryview(store)[a.offset:]
    return a.pointer


@api
def rcGetError(ctx) -> int:
    return ctx.errors.take()


@api
def rcGetErrorReason(ctx) -> str:
    """The reason of the last error this context reported (the one rcGetError returns or
    returned, or the last one raised with error checking on); "" before any. rcGetError
    does not clear it."""
    return ctx.errors.reason


@api
def rcGetString(ctx, name) -> str | None:
    """RC_VENDOR, RC_RENDERER, RC_VERSION, RC_EXTENSIONS; this project's RC_PRECISION_SIMX (the
    device model's variant) and RC_COMPAT_PROFILE (the convention profile, docs/api.md)."""
    name = args.enum(name, "name")
    if name == RC_COMPAT_PROFILE:
        return ctx.compat.name
    board = ctx.driver is not None and not ctx.driver.is_model
    if name == RC_PRECISION_SIMX and not board:
        return ctx.precision
    if name == RC_BOARDS:
        return "" if ctx.driver is None else "\n".join(ctx.driver.board_names())
    if name == RC_EXTENSIONS and not board:
        return " ".join(e for e in (STRINGS[RC_EXTENSIONS], PRECISION_EXTENSION) if e)
    if name not in STRINGS:
        raise invalid_enum(f"string name {constant_name(name)}")
    return STRINGS[name]

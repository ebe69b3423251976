"""Capabilities, hints and render options (API.md 5, 11): rcEnable / rcDisable /
rcIsEnabled, rcHint, rcDepthBounce, rcClearColor, rcClear, and this project's
rcMinDistance (the hardware's minimum hit distance, AST.min_dist).

Global options (shadows, LOD, ray depth, threshold, background) go to the driver's
``Options`` at each frame; the three per-primitive RC_USE_* flags are latched into the
triangles drawn while they are set; RC_TEXTURE_2D / _NORMAL switch the current material's
texture slots; RC_LIGHTi / RC_LIGHTING the lights.
"""
from __future__ import annotations

from rcddk.scene import (FLAG_TEXTURE_ALPHA_SHADOW, FLAG_TEXTURE_ONLY, FLAG_TRANSMITTANCE_SHADOW,
                         MIN_DIST_DEFAULT, MIN_DIST_RANGE)

from . import args
from .arrays import CLIENT_STATES, KINDS
from .constants import (RC_DONT_CARE, RC_FASTEST, RC_FASTEST_AND_NICEST, RC_LIGHT0, RC_LIGHTING,
                        RC_MATRIX_PALETTE_OES, RC_MIPMAP_HINT, RC_NICEST, RC_POINT_SIZE_ARRAY_OES,
                        RC_RAYBOUNCE_THRESHOLD_HINT, RC_RENDERING_HINT, RC_TEXTURE_2D,
                        RC_TEXTURE_2D_NORMAL, RC_THRESHOLD_LEVEL0, RC_USE_COLOR_SHADOW,
                        RC_USE_SHADOW, RC_USE_TEXTURE_ALPHA_SHADOW, RC_USE_TEXTURE_ONLY,
                        RC_USE_TRANSMITTANCE_SHADOW)
from .accepted import Enums
from .entry import api
from .errors import invalid_value
from .materials import DIFFUSE_SLOT, NORMAL_SLOT

MAX_DEPTH_BOUNCE = 14
VENDOR_DEPTH_BOUNCE = 0
"""The initial depth bounce under the ``depth_bounce`` switch: the vendor leaves the member
uninitialised, 0 on a fresh heap (API.md 0.5), primary rays only."""
PRIMITIVE_FLAGS = {RC_USE_TRANSMITTANCE_SHADOW: FLAG_TRANSMITTANCE_SHADOW,
                   RC_USE_TEXTURE_ONLY: FLAG_TEXTURE_ONLY,
                   RC_USE_TEXTURE_ALPHA_SHADOW: FLAG_TEXTURE_ALPHA_SHADOW}
INERT_CAPS = Enums.of("capability", """RC_ALPHA_TEST RC_BLEND RC_COLOR_LOGIC_OP RC_CLIP_PLANE0
    RC_CLIP_PLANE1 RC_CLIP_PLANE2 RC_CLIP_PLANE3 RC_CLIP_PLANE4 RC_CLIP_PLANE5 RC_COLOR_MATERIAL
    RC_CULL_FACE RC_DEPTH_TEST RC_DITHER RC_FOG RC_LINE_SMOOTH RC_MULTISAMPLE RC_NORMALIZE
    RC_POINT_SMOOTH RC_POINT_SPRITE_OES RC_POLYGON_OFFSET_FILL RC_RESCALE_NORMAL
    RC_SAMPLE_ALPHA_TO_COVERAGE RC_SAMPLE_ALPHA_TO_ONE RC_SAMPLE_COVERAGE RC_SCISSOR_TEST
    RC_STENCIL_TEST""")
"""GL capabilities rcEnable accepts and that have no effect (rcIsEnabled says false)."""
INERT_HINTS = Enums.of("hint target", """RC_FOG_HINT RC_GENERATE_MIPMAP_HINT RC_LINE_SMOOTH_HINT
    RC_PERSPECTIVE_CORRECTION_HINT RC_POINT_SMOOTH_HINT""")
RENDERING_MODES = {RC_DONT_CARE: (0, 0, 0), RC_FASTEST: (0, 1, 16), RC_NICEST: (1, 0, 0),
                   RC_FASTEST_AND_NICEST: (1, 1, 16)}  # super-sampling, adaptive, size
CAPABILITIES = Enums.of("capability", """RC_LIGHTING RC_LIGHT0 RC_LIGHT1 RC_LIGHT2 RC_LIGHT3
    RC_LIGHT4 RC_LIGHT5 RC_LIGHT6 RC_LIGHT7 RC_TEXTURE_2D RC_TEXTURE_2D_NORMAL RC_USE_SHADOW
    RC_USE_COLOR_SHADOW RC_USE_TRANSMITTANCE_SHADOW RC_USE_TEXTURE_ONLY RC_USE_TEXTURE_ALPHA_SHADOW
    RC_MATRIX_PALETTE_OES""") | INERT_CAPS
"""rcEnable / rcDisable; the GL capabilities after RC_MATRIX_PALETTE_OES are accepted and
have no effect (INERT_CAPS)."""
HINT_TARGETS = Enums.of("hint target", "RC_MIPMAP_HINT RC_RAYBOUNCE_THRESHOLD_HINT RC_RENDERING_HINT") | INERT_HINTS
MIPMAP_MODES = Enums.of("RC_MIPMAP_HINT mode", "RC_DONT_CARE RC_FASTEST RC_NICEST",
                        doc="RC_DONT_CARE / RC_FASTEST: mipmaps (LOD) on; RC_NICEST: off")
THRESHOLD_MODES = Enums.of("RC_RAYBOUNCE_THRESHOLD_HINT mode", "RC_DONT_CARE " + " ".join(
    f"RC_THRESHOLD_LEVEL{i}" for i in range(10)),
    doc="RC_DONT_CARE: no threshold; RC_THRESHOLD_LEVELi: a secondary ray whose largest "
        "colour weight is below (i + 1)% is not cast")
RENDERING_HINT_MODES = Enums.of_values(
    "RC_RENDERING_HINT mode", RENDERING_MODES,
    doc="RC_NICEST: super sampling; RC_FASTEST: adaptive rendering (size 16; not modelled by "
        "the simulator); RC_FASTEST_AND_NICEST: both; RC_DONT_CARE: neither")
HINT_MODES = {RC_MIPMAP_HINT: MIPMAP_MODES, RC_RAYBOUNCE_THRESHOLD_HINT: THRESHOLD_MODES,
              RC_RENDERING_HINT: RENDERING_HINT_MODES}


class OptionState:
    def __init__(self) -> None:
        self.shadow = True
        self.color_shadow = True
        self.primitive_flags = 0
        self.lod = True
        self.threshold_weight = 0.0
        self.rendering = RENDERING_MODES[RC_DONT_CARE]
        self.depth_bounce = 10
        self.clear_color = (0.0, 0.0, 0.0, 0.0)
        self.min_dist = MIN_DIST_DEFAULT


def _set_cap(ctx, cap, on: bool) -> None:
    cap = args.enum(cap, "cap")
    o = ctx.options
    if RC_LIGHT0 <= cap < RC_LIGHT0 + 8:
        ctx.lights.enable(cap - RC_LIGHT0, on)
    elif cap == RC_LIGHTING:
        ctx.lights.lighting = on
    elif cap == RC_TEXTURE_2D:
        ctx.materials.cur.slots[DIFFUSE_SLOT].enabled = on
    elif cap == RC_TEXTURE_2D_NORMAL:
        ctx.materials.cur.slots[NORMAL_SLOT].enabled = on
    elif cap == RC_USE_SHADOW:
        o.shadow = on
    elif cap == RC_USE_COLOR_SHADOW:
        o.color_shadow = on
    elif cap in PRIMITIVE_FLAGS:
        o.primitive_flags = (o.primitive_flags | PRIMITIVE_FLAGS[cap]) if on else \
            (o.primitive_flags & ~PRIMITIVE_FLAGS[cap])
    elif cap == RC_MATRIX_PALETTE_OES:
        ctx.matrices.palette_enabled = on
        ctx.matrices.palette_index = 0
    else:
        CAPABILITIES.check(cap)  # the inert ones


@api(accepts={"cap": CAPABILITIES})
def rcEnable(ctx, cap) -> None:
    _set_cap(ctx, cap, True)


@api(accepts={"cap": CAPABILITIES})
def rcDisable(ctx, cap) -> None:
    _set_cap(ctx, cap, False)


def cap_state(ctx, cap: int) -> bool | None:
    """The state of a cap rcIsEnabled knows; None if unknown."""
    o = ctx.options
    if RC_LIGHT0 <= cap < RC_LIGHT0 + 8:
        return (cap - RC_LIGHT0) in ctx.lights.enabled_order
    if cap == RC_LIGHTING:
        return ctx.lights.lighting
    if cap == RC_TEXTURE_2D:
        return ctx.materials.cur.slots[DIFFUSE_SLOT].enabled
    if cap == RC_TEXTURE_2D_NORMAL:
        return ctx.materials.cur.slots[NORMAL_SLOT].enabled
    if cap == RC_USE_SHADOW:
        return o.shadow
    if cap == RC_USE_COLOR_SHADOW:
        return o.color_shadow
    if cap in PRIMITIVE_FLAGS:
        return bool(o.primitive_flags & PRIMITIVE_FLAGS[cap])
    if cap == RC_MATRIX_PALETTE_OES:
        return ctx.matrices.palette_enabled
    if cap in KINDS:
        return ctx.arrays[cap].enabled
    if cap in INERT_CAPS or cap == RC_POINT_SIZE_ARRAY_OES:
        return False
    return None


ENABLED_QUERIES = Enums.union("rcIsEnabled capability", CAPABILITIES, CLIENT_STATES,
                              doc="the capabilities and the client arrays")


@api(on_error=0, accepts={"cap": ENABLED_QUERIES})
def rcIsEnabled(ctx, cap) -> int:
    state = cap_state(ctx, ENABLED_QUERIES.check(args.enum(cap, "cap")))
    assert state is not None, f"{cap}: declared in ENABLED_QUERIES, unknown to cap_state"
    return int(state)


@api(accepts={"target": HINT_TARGETS, "mode": HINT_MODES})
def rcHint(ctx, target, mode) -> None:
    """Modes are checked per target (HINT_MODES); the GL targets without an effect take any
    mode."""
    target, mode = HINT_TARGETS.check(args.enum(target, "target")), args.enum(mode, "mode")
    if target in HINT_MODES:
        HINT_MODES[target].check(mode)
    o = ctx.options
    if target == RC_MIPMAP_HINT:
        o.lod = mode != RC_NICEST
    elif target == RC_RAYBOUNCE_THRESHOLD_HINT:
        o.threshold_weight = 0.0 if mode == RC_DONT_CARE else (mode - RC_THRESHOLD_LEVEL0 + 1) * 0.01
    elif target == RC_RENDERING_HINT:
        o.rendering = RENDERING_MODES[mode]


@api
def rcDepthBounce(ctx, value) -> None:
    ctx.options.depth_bounce = max(0, min(MAX_DEPTH_BOUNCE, args.integer(value, "value")))


@api
def rcClearColor(ctx, red, green, blue, alpha) -> None:
    ctx.options.clear_color = tuple(args.number(c) for c in (red, green, blue, alpha))


@api
def rcClearColorx(ctx, red, green, blue, alpha) -> None:
    unsigned = ctx.compat.has("fixed_unsigned")
    ctx.options.clear_color = tuple(args.fixed(c, unsigned=unsigned) for c in (red, green, blue, alpha))


def _min_distance(ctx, d: float) -> None:
    lo, hi = MIN_DIST_RANGE
    if not lo <= d <= hi:
        raise invalid_value(f"distance {d}: must be within the f24 range [2^-62, {hi:g}]")
    ctx.options.min_dist = d


@api
def rcMinDistance(ctx, distance) -> None:
    """The minimum hit distance: a hit nearer than it to a ray's origin is ignored (the
    device keeps the power of two at or below ``distance``; default 2^-15)."""
    _min_distance(ctx, args.number(distance, "distance"))


@api
def rcMinDistancex(ctx, distance) -> None:
    """rcMinDistance with a fixed-point (S15.16) distance."""
    _min_distance(ctx, args.fixed(distance, "distance", unsigned=ctx.compat.has("fixed_unsigned")))


@api
def rcClear(ctx, mask) -> None:
    """A no-op, as in the vendor code: every frame starts from the background."""
    args.integer(mask, "mask")


@api(on_error=0, accepts={"cap": ENABLED_QUERIES})
def rcIsEnable(ctx, cap) -> int:
    """The specification's name of rcIsEnabled."""
    return rcIsEnabled.__wrapped__(ctx, cap)

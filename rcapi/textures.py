"""Textures (API.md 3): objects with an image and its generated mip chain, applied
through the diffuse / normal-map slots of the current material.

``rcBindTexture`` makes a texture current (the target of ``rcTexImage2D``) and attaches
it to the slot of the current material; a slot shows its texture when enabled with
``rcEnable(RC_TEXTURE_2D / RC_TEXTURE_2D_NORMAL)`` and the texture has an image. Wrap modes
belong to the material's slot; GENERATE_MIPMAP and the (inert) filters are global.
Deleting a name frees it; materials that use the object keep it alive.
Texels are kept as (H, W, 4) uint8 RGBA levels; ``rcddk.textures`` tiles them into device
memory when a frame needs them.
"""
from __future__ import annotations

import numpy as np

from rcddk.textures import mip_chain
from . import args, typed
from .constants import (RC_GENERATE_MIPMAP, RC_INVALID_VALUE, RC_LINEAR, RC_NEAREST_MIPMAP_LINEAR,
                        RC_RGB, RC_SHORT, RC_TEXTURE_2D, RC_TEXTURE_2D_NORMAL,
                        RC_TEXTURE_MIN_FILTER, RC_TEXTURE_WRAP_S, RC_TEXTURE_WRAP_T,
                        RC_UNSIGNED_SHORT)
from .accepted import Enums
from .entry import api
from .names import NAME_LIMIT, count, lowest_free_names, names_arg
from .errors import constant_name, invalid_enum, invalid_operation, invalid_value
from .materials import DIFFUSE_SLOT, NORMAL_SLOT

TARGET_SLOTS = {RC_TEXTURE_2D: DIFFUSE_SLOT, RC_TEXTURE_2D_NORMAL: NORMAL_SLOT}
WRAPS = Enums.of("wrap mode", "RC_REPEAT RC_CLAMP_TO_EDGE RC_MIRRORED_REPEAT")
TARGETS = Enums.of("texture target", "RC_TEXTURE_2D RC_TEXTURE_2D_NORMAL",
                   doc="RC_TEXTURE_2D: the diffuse slot; RC_TEXTURE_2D_NORMAL: the normal map")
FORMATS = Enums.of("texture format", "RC_RGB RC_RGBA")
INTERNAL_FORMATS = Enums.of("internalformat", "RC_RGB RC_RGBA", error=RC_INVALID_VALUE,
                            doc="must equal format (else RC_INVALID_OPERATION)")
TEXEL_TYPES = Enums.of("texel type", "RC_UNSIGNED_BYTE RC_BYTE RC_UNSIGNED_SHORT RC_SHORT",
                       doc="RC_UNSIGNED_SHORT / RC_SHORT are RGB565 and need format RC_RGB")
PARAMETERS = Enums.of("texture parameter", """RC_TEXTURE_WRAP_S RC_TEXTURE_WRAP_T RC_GENERATE_MIPMAP
    RC_TEXTURE_MIN_FILTER RC_TEXTURE_MAG_FILTER""",
                      doc="the filters are stored and returned, not used: the device filters "
                          "with its mip chain")
MIN_SIZE, MAX_SIZE = 16, 1024


class TextureObject:
    def __init__(self, name: int) -> None:
        self.name = name
        self.levels: list[np.ndarray] | None = None  # (H, W, 4) uint8 RGBA, level 0 first
        self.version = 0  # bumped at every upload: the device copy is redone

    @property
    def has_image(self) -> bool:
        return self.levels is not None

    @property
    def size(self) -> tuple[int, int]:
        assert self.levels is not None, f"texture {self.name}: its size asked before an image"
        h, w = self.levels[0].shape[:2]
        return w, h


class TextureState:
    def __init__(self) -> None:
        self.objects: dict[int, TextureObject] = {0: TextureObject(0)}
        self.current = self.objects[0]
        self.generate_mipmap = True
        self.min_filter = RC_NEAREST_MIPMAP_LINEAR
        self.mag_filter = RC_LINEAR
        self.alpha = 16

    def on_bind_material(self, m) -> None:
        """rcBindMaterial: the current texture becomes the material's diffuse texture."""
        t = m.slots[DIFFUSE_SLOT].texture
        self.current = t if t is not None else self.objects[0]


def decode_pixels(raw: np.ndarray, width: int, height: int, fmt: int, type_: int,
                  alpha: int) -> np.ndarray:
    """Tightly packed rows -> (H, W, 4) uint8 RGBA; RGB gets ``alpha``; 565 expands."""
    n = width * height
    if type_ in (RC_SHORT, RC_UNSIGNED_SHORT):
        if raw.size < 2 * n:
            raise invalid_value(f"pixels hold {raw.size} bytes; {width}x{height} RGB565 needs {2 * n}")
        v = raw[:2 * n].view("<u2").astype(np.uint16)
        r, g, b = (v >> 11) & 31, (v >> 5) & 63, v & 31
        rgb = np.stack([(r << 3) | (r >> 2), (g << 2) | (g >> 4), (b << 3) | (b >> 2)], axis=-1)
        out = np.concatenate([rgb.astype(np.uint8), np.full((n, 1), alpha, np.uint8)], axis=1)
    else:
        comps = 3 if fmt == RC_RGB else 4
        if raw.size < comps * n:
            raise invalid_value(f"pixels hold {raw.size} bytes; {width}x{height} needs {comps * n}")
        px = raw[:comps * n].reshape(n, comps)
        out = px if comps == 4 else np.concatenate([px, np.full((n, 1), alpha, np.uint8)], axis=1)
    return np.ascontiguousarray(out.reshape(height, width, 4), dtype=np.uint8)


def _target(target) -> int:
    return TARGETS.check(args.enum(target, "target"))


@api(accepts={"target": TARGETS})
def rcBindTexture(ctx, target, texture) -> None:
    slot = TARGET_SLOTS[_target(target)]
    name = args.enum(texture, "texture")
    if name < 0 or name > 0xFFFFFFFF:
        raise invalid_value(f"texture name {name}")
    ts = ctx.textures
    obj = ts.objects.get(name)
    if obj is None:
        obj = ts.objects[name] = TextureObject(name)
    ts.current = obj
    ctx.materials.cur.slots[slot].texture = None if name == 0 else obj


@api(on_error=lambda n, *a: [])
def rcGenTextures(ctx, n, textures=None) -> list[int]:
    names = lowest_free_names(ctx.textures.objects, count(n), limit=NAME_LIMIT)
    for name in names:
        ctx.textures.objects[name] = TextureObject(name)
    if textures is not None:
        args.out(textures, np.array(names, dtype=np.int64))
    return names


@api
def rcDeleteTextures(ctx, n, textures) -> None:
    ts = ctx.textures
    for name in names_arg(n, textures, "textures"):
        if name != 0 and name in ts.objects:
            obj = ts.objects.pop(name)
            if ts.current is obj:
                ts.current = ts.objects[0]


@api(on_error=0)
def rcIsTexture(ctx, texture) -> int:
    return int(args.enum(texture, "texture") in ctx.textures.objects)


def _is_pow2(v: int) -> bool:
    return v > 0 and v & (v - 1) == 0


@api(accepts={"target": TARGETS, "internalformat": INTERNAL_FORMATS, "format": FORMATS,
             "type": TEXEL_TYPES})
def rcTexImage2D(ctx, target, level, internalformat, width, height, border, format, type,
                 pixels) -> None:
    _target(target)
    fmt = args.enum(format, "format")
    level, ifmt = args.integer(level, "level"), args.integer(internalformat, "internalformat")
    width, height = args.integer(width, "width"), args.integer(height, "height")
    border, type_ = args.integer(border, "border"), args.enum(type, "type")
    FORMATS.check(fmt)
    INTERNAL_FORMATS.check(ifmt)
    if ifmt != fmt:
        raise invalid_operation("format and internalformat differ")
    if pixels is None and ctx.compat.has("teximage_null"):
        return  # the vendor returns silently here, before its other checks (rcapi.compat)
    if border != 0 or level != 0 or width <= 0 or height <= 0:
        raise invalid_value(f"level {level}, border {border}, size {width}x{height}: level 0 "
                            "(mipmaps are generated), border 0, positive size")
    if not (_is_pow2(width) and _is_pow2(height) and MIN_SIZE <= width <= MAX_SIZE
            and MIN_SIZE <= height <= MAX_SIZE):
        raise invalid_value(f"texture size {width}x{height}: powers of two, {MIN_SIZE}..{MAX_SIZE}")
    if TEXEL_TYPES.check(type_) in (RC_SHORT, RC_UNSIGNED_SHORT) and fmt != RC_RGB:
        raise invalid_enum(f"texel type {constant_name(type_)}: RC_UNSIGNED_BYTE / RC_BYTE, or RC_SHORT / "
                           "RC_UNSIGNED_SHORT (RGB565) with RC_RGB")
    ts = ctx.textures
    if pixels is None:
        image = np.zeros((height, width, 4), np.uint8)
        if fmt == RC_RGB:
            image[..., 3] = ts.alpha
    else:
        per_texel = 1 if type_ in (RC_SHORT, RC_UNSIGNED_SHORT) else 3 if fmt == RC_RGB else 4
        typed.check_pointer(pixels, type_, "pixels")
        raw = typed.declared_bytes(pixels, type_, "pixels", width * height * per_texel)
        image = decode_pixels(raw, width, height, fmt, type_, ts.alpha)
    obj = ts.current
    obj.levels = mip_chain(image) if ts.generate_mipmap else [image]
    obj.version += 1


@api
def rcTexSubImage2D(ctx, *a) -> None:
    raise invalid_operation("rcTexSubImage2D is not implemented (vendor API)")


@api
def rcTextureAlpha(ctx, value) -> None:
    ctx.textures.alpha = args.enum(value, "value") & 0xFF


def _tex_parameter(ctx, target, pname, value: int) -> None:
    slot = ctx.materials.cur.slots[TARGET_SLOTS[_target(target)]]
    pname = PARAMETERS.check(args.enum(pname, "pname"))
    if pname in (RC_TEXTURE_WRAP_S, RC_TEXTURE_WRAP_T):
        WRAPS.check(value)
        if pname == RC_TEXTURE_WRAP_S:
            slot.wrap_s = value
        else:
            slot.wrap_t = value
    elif pname == RC_GENERATE_MIPMAP:
        ctx.textures.generate_mipmap = value != 0
    elif pname == RC_TEXTURE_MIN_FILTER:
        ctx.textures.min_filter = value
    else:
        ctx.textures.mag_filter = value


def _float_param(v) -> int:
    return int(args.number(v, "param"))


@api(accepts={"target": TARGETS, "pname": PARAMETERS})
def rcTexParameterf(ctx, target, pname, param) -> None:
    _tex_parameter(ctx, target, pname, _float_param(param))


@api(accepts={"target": TARGETS, "pname": PARAMETERS})
def rcTexParameteri(ctx, target, pname, param) -> None:
    _tex_parameter(ctx, target, pname, args.integer(param, "param"))


@api(accepts={"target": TARGETS, "pname": PARAMETERS})
def rcTexParameterx(ctx, target, pname, param) -> None:
    _tex_parameter(ctx, target, pname, args.int32(args.integer(param, "param")))


@api(accepts={"target": TARGETS, "pname": PARAMETERS})
def rcTexParameterfv(ctx, target, pname, params) -> None:
    _tex_parameter(ctx, target, pname, int(args.values(params, 1, "f")[0]))


@api(accepts={"target": TARGETS, "pname": PARAMETERS})
def rcTexParameteriv(ctx, target, pname, params) -> None:
    _tex_parameter(ctx, target, pname, int(args.values(params, 1, "i")[0]))


@api(accepts={"target": TARGETS, "pname": PARAMETERS})
def rcTexParameterxv(ctx, target, pname, params) -> None:
    _tex_parameter(ctx, target, pname, int(args.values(params, 1, "i")[0]))


def tex_parameter_value(ctx, target, pname) -> int:
    slot = ctx.materials.cur.slots[TARGET_SLOTS[_target(target)]]
    pname = PARAMETERS.check(args.enum(pname, "pname"))
    if pname == RC_TEXTURE_WRAP_S:
        return slot.wrap_s
    if pname == RC_TEXTURE_WRAP_T:
        return slot.wrap_t
    if pname == RC_GENERATE_MIPMAP:
        return int(ctx.textures.generate_mipmap)
    if pname == RC_TEXTURE_MIN_FILTER:
        return ctx.textures.min_filter
    return ctx.textures.mag_filter


@api(on_error=lambda target, pname, params=None: params,
     accepts={"target": TARGETS, "pname": PARAMETERS})
def rcGetTexParameterfv(ctx, target, pname, params=None):
    return args.out(params, np.array([tex_parameter_value(ctx, target, pname)], dtype=np.float32))


@api(on_error=lambda target, pname, params=None: params,
     accepts={"target": TARGETS, "pname": PARAMETERS})
def rcGetTexParameteriv(ctx, target, pname, params=None):
    return args.out(params, np.array([tex_parameter_value(ctx, target, pname)], dtype=np.int32))


@api(on_error=lambda target, pname, params=None: params,
     accepts={"target": TARGETS, "pname": PARAMETERS})
def rcGetTexParameterxv(ctx, target, pname, params=None):
    return args.out(params, np.array([tex_parameter_value(ctx, target, pname)], dtype=np.int32))

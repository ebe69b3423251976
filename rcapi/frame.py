"""The frame (API.md 0.4, 11): static and dynamic triangles, rcFinish, the scene calls and
the readback extension rcReadPixels.

Triangles are consumed at draw time into world space. Draws between rcStaticSceneBegin /
End form the static scene (its kd-tree built once, at End, kept until rcSceneAllInit); the
others are dynamic and last one frame. rcFinish hands the frame to the driver (camera,
lights, materials, textures, options as they are now), renders, keeps the image for
rcReadPixels, and resets the modelview and texture matrices. ``Context.last_frame`` keeps
what the driver was given, so tests can check the geometry without rendering.

A failure below the API inside rcFinish or rcStaticSceneEnd is an error code, never an
exception that leaves the context stuck (``driver_errors``): device or host memory
exhausted is RC_OUT_OF_MEMORY, a value the driver refuses RC_INVALID_VALUE, an error the
device reports for the frame RC_INVALID_OPERATION. rcFinish consumes the frame all the
same (the dynamic geometry is dropped, the matrices reset, and the frame has no image:
rcReadPixels reads 0). rcStaticSceneEnd closes the static scene and discards the draws
since rcStaticSceneBegin: the static scene stays what it was before (empty if even that no
longer fits). A failed link (``rchal`` ``TransportError``) is no API error: it propagates,
after the same clean-up, so the application can reconnect.
"""
from __future__ import annotations

import contextlib
from dataclasses import dataclass

import numpy as np

from rcddk.driver import DeviceError
from rcddk.scene import Camera, Light, Material, Options, TriangleSet
from rcddk.textures import TextureUpload, release_texture, texture_word, upload_texture
from rchal.provenance import provenance

from . import args
from .constants import (RC_CLAMP_TO_EDGE, RC_INVALID_OPERATION, RC_INVALID_VALUE,
                        RC_MIRRORED_REPEAT, RC_OUT_OF_MEMORY, RC_RGB)
from .accepted import Enums
from .entry import api
from .errors import RCError, invalid_value
from .materials import DIFFUSE_SLOT, NORMAL_SLOT, MaterialState, bind


def _empty() -> TriangleSet:
    return TriangleSet(np.zeros((0, 3, 3), np.float32))


class FrameState:
    def __init__(self) -> None:
        self.static: TriangleSet = _empty()
        self.pending: list[TriangleSet] = []
        self.dynamic: list[TriangleSet] = []
        self.in_static = False
        self.drawn = False       # triangles were drawn since the last rcFinish
        self.must_finish = True  # the vendor's m_bMustDoFinish: set at creation and by a swap

    def add(self, tris: TriangleSet) -> None:
        (self.pending if self.in_static else self.dynamic).append(tris)
        self.drawn = True

    def swapped(self) -> None:
        """What eglSwapBuffers after rcFinish does to the vendor's next rcFinish: it renders
        (the framework calls this after each frame's rcFinish)."""
        self.must_finish = True

    def dynamic_set(self) -> TriangleSet:
        return TriangleSet.concat(self.dynamic)


@dataclass
class FrameRecord:
    """What one rcFinish gave the driver, and the image it got back (None if not rendered)."""

    static: TriangleSet
    dynamic: TriangleSet
    camera: Camera
    lights: list[Light]
    materials: dict[int, Material]
    options: Options
    width: int
    height: int
    image: np.ndarray | None = None
    times: object = None
    boards: object = None
    """The driver's BoardFigures of the frame over several boards (blocks, ticks and board
    time of each card, bytes broadcast); None with one device."""

    @property
    def triangles(self) -> TriangleSet:
        """Static and dynamic triangles of the frame, world space."""
        return TriangleSet.concat([self.static, self.dynamic])


def _wrap_bits(slot) -> dict:
    return dict(repeat_u=slot.wrap_s != RC_CLAMP_TO_EDGE, repeat_v=slot.wrap_t != RC_CLAMP_TO_EDGE,
                mirror_u=slot.wrap_s == RC_MIRRORED_REPEAT, mirror_v=slot.wrap_t == RC_MIRRORED_REPEAT)


class DeviceSync:
    """Keeps the driver's materials and device texture copies in step with the API."""

    def __init__(self, driver) -> None:
        self.driver = driver
        self.materials: dict[int, Material] = {}
        self.uploads: dict[int, tuple[object, int, TextureUpload]] = {}  # id(obj) -> (obj, version, up)

    def _upload(self, tex):
        if tex is None or not tex.has_image:
            return None
        if self.driver is None:
            return None
        cur = self.uploads.get(id(tex))
        if cur is not None and cur[1] == tex.version:
            return cur[2]
        if cur is not None:
            release_texture(self.driver, cur[2])
        up = upload_texture(self.driver, tex.levels)
        self.uploads[id(tex)] = (tex, tex.version, up)
        return up

    def material(self, m: MaterialState) -> Material:
        words = []
        for slot in m.slots:
            up = self._upload(slot.texture)
            enable = slot.enabled and slot.texture is not None and slot.texture.has_image
            words.append(texture_word(up if enable else None, enable=enable, **_wrap_bits(slot)))
        register = m.register_diffuse  # the vendor's AMBIENT_AND_DIFFUSE (rcapi.compat)
        return Material(tuple(m.ambient), tuple(m.diffuse if register is None else register),
                        tuple(m.specular), m.specular_level, m.shininess, m.reflection,
                        m.transmittance, m.refraction_index, words[DIFFUSE_SLOT], words[NORMAL_SLOT],
                        transmit_diffuse=None if register is None else tuple(m.diffuse))

    def sync_materials(self, table) -> dict[int, Material]:
        out = {name: self.material(m) for name, m in table.objects.items()}
        if self.driver is not None:
            for name, mat in out.items():
                if self.materials.get(name) != mat:
                    with provenance(table.objects[name].origin or "defaults"):
                        self.driver.set_material(name, mat)
                    self.materials[name] = mat
            live = {id(s.texture) for m in table.objects.values() for s in m.slots if s.texture}
            for key in [k for k in self.uploads if k not in live]:
                release_texture(self.driver, self.uploads.pop(key)[2])
        return out


def _options(ctx) -> Options:
    o = ctx.options
    ss, adaptive, size = o.rendering
    return Options(shadow=o.shadow, color_shadow=o.color_shadow, lod=o.lod,
                   ray_bounce=o.depth_bounce, threshold_weight=o.threshold_weight,
                   background=tuple(o.clear_color[:3]), super_sampling=bool(ss),
                   adaptive_render=bool(adaptive), adaptive_size=size, min_dist=o.min_dist,
                   extra={"clear_alpha": o.clear_color[3]})


@contextlib.contextmanager
def driver_errors(what: str):
    """The driver's and the host's failures as the API's error codes (see the docstring)."""
    try:
        yield
    except MemoryError as e:  # rcddk's OutOfDeviceMemory, or the host's
        raise RCError(RC_OUT_OF_MEMORY, f"{what}: {type(e).__name__}: {e}") from None
    except ValueError as e:
        raise RCError(RC_INVALID_VALUE, f"{what}: the driver refused a value: {e}") from None
    except DeviceError as e:
        raise RCError(RC_INVALID_OPERATION, f"{what}: {e}") from None


def _render(ctx, dyn: TriangleSet) -> FrameRecord:
    w, h = ctx.camera.viewport[2], ctx.camera.viewport[3]
    rec = FrameRecord(ctx.frame.static, dyn, ctx.camera.driver_camera(ctx.compat),
                      ctx.lights.driver_lights(ctx.compat),
                      ctx.sync.sync_materials(ctx.materials), _options(ctx), w, h)
    ctx.last_frame = rec
    d = ctx.driver
    if d is not None:
        if w and h:
            if (d.width, d.height) != (w, h):
                d.set_resolution(w, h)
            d.camera, d.options, d.lights = rec.camera, rec.options, rec.lights
            rec.image = d.render(dyn if len(dyn) else None)
            rec.times = d.times
            rec.boards = d.board_figures
        else:
            rec.image = np.zeros((h, w, 3), np.uint8)
        ctx.framebuffer = rec.image
    return rec


def finish(ctx) -> FrameRecord | None:
    """Render the frame; None when the ``finish_skip`` switch skips it (the vendor renders
    only when triangles were drawn since the last rcFinish, or a swap came between: the
    skipped call changes nothing, the last image stays)."""
    fr = ctx.frame
    if fr.in_static:
        raise RCError(RC_INVALID_OPERATION, "rcFinish between rcStaticSceneBegin and rcStaticSceneEnd")
    if not (fr.drawn or fr.must_finish) and ctx.compat.has("finish_skip"):
        return None
    fr.drawn = fr.must_finish = False
    ctx.framebuffer = None
    try:
        with driver_errors("rcFinish"):
            return _render(ctx, fr.dynamic_set())
    finally:  # the frame is consumed, rendered or not
        fr.dynamic = []
        ctx.matrices.reset_frame()


@api
def rcFinish(ctx) -> None:
    finish(ctx)


@api
def rcFlush(ctx) -> None:
    finish(ctx)


@api
def rcStaticSceneBegin(ctx) -> None:
    ctx.frame.in_static = True
    ctx.frame.pending = []


@api
def rcStaticSceneEnd(ctx) -> None:
    fr = ctx.frame
    pending = fr.pending if fr.in_static else []
    fr.in_static, fr.pending = False, []
    if not any(len(t) for t in pending):
        return
    ctx.matrices.reset_frame()
    try:
        with driver_errors("rcStaticSceneEnd"):
            static = TriangleSet.concat([fr.static, *pending])
            if ctx.driver is not None:
                ctx.driver.set_static(static)
    except RCError:
        _restore_static(ctx)
        raise
    fr.static = static


def _restore_static(ctx) -> None:
    """After a failed rcStaticSceneEnd: the device's static scene as it was, else none."""
    fr = ctx.frame
    if ctx.driver is None:
        return
    try:
        with driver_errors("rcStaticSceneEnd"):
            ctx.driver.set_static(fr.static if len(fr.static) else None)
    except RCError:
        ctx.driver.set_static(None)
        fr.static = _empty()


@api
def rcSceneAllInit(ctx) -> None:
    fr = ctx.frame
    if ctx.driver is not None:
        ctx.driver.set_static(None)
    fr.static, fr.pending, fr.dynamic, fr.in_static = _empty(), [], [], False
    bind(ctx, 0)


PIXEL_FORMATS = Enums.of("format", "RC_RGB RC_RGBA", doc="RC_RGBA reads alpha 255")
PIXEL_TYPES = Enums.of("type", "RC_UNSIGNED_BYTE")


@api(on_error=lambda *a, **k: k.get("pixels", a[6] if len(a) > 6 else None),
     accepts={"format": PIXEL_FORMATS, "type": PIXEL_TYPES})
def rcReadPixels(ctx, x, y, width, height, format, type, pixels=None):
    """The extension: the last frame's pixels, rows top to bottom; (x, y) is the lower-left
    corner in GL window coordinates (y = 0 is the bottom row). Pixels outside the frame
    read as 0; RGBA gives alpha 255. The size is at most the surface (the context's size,
    or the last frame's when the viewport made it larger), checked before any allocation."""
    x, y = args.integer(x, "x"), args.integer(y, "y")
    width, height = args.integer(width, "width"), args.integer(height, "height")
    fmt, type_ = args.enum(format, "format"), args.enum(type, "type")
    PIXEL_FORMATS.check(fmt)
    PIXEL_TYPES.check(type_)
    img = ctx.framebuffer
    sw, sh = max(ctx.width, 0 if img is None else img.shape[1]), \
        max(ctx.height, 0 if img is None else img.shape[0])
    if not (0 <= width <= sw and 0 <= height <= sh):
        raise invalid_value(f"size {width}x{height}: at most the surface, {sw}x{sh}")
    comps = 3 if fmt == RC_RGB else 4
    out = np.zeros((height, width, comps), np.uint8)
    if img is not None and width and height:
        fh, fw = img.shape[:2]
        # output row i is window row y + height - 1 - i, i.e. image row fh - y - height + i
        top = fh - y - height
        r0, r1 = max(0, -top), min(height, fh - top)
        c0, c1 = max(0, -x), min(width, fw - x)
        if r0 < r1 and c0 < c1:
            out[r0:r1, c0:c1, :3] = img[top + r0:top + r1, x + c0:x + c1]
            if comps == 4:
                out[r0:r1, c0:c1, 3] = 255
    return args.out(pixels, out.ravel()) if pixels is not None else out

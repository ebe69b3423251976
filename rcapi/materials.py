"""Materials (API.md 2, 11): 512 slots that own their textures; rcColor4*.

Name 0 is the default material and always exists. A new name (rcGenMaterials, or binding
an unknown name) starts as a copy of the current material, texture slots included. Every
triangle keeps the name of the material current when it was drawn; the slots' values are
sent to the hardware at each frame (a change after drawing affects triangles already drawn,
as in the vendor's register model).
"""
from __future__ import annotations

import copy
import itertools
from dataclasses import dataclass, field

import numpy as np

from rchal.provenance import current, label_text

from . import args
from .constants import (RC_AMBIENT, RC_AMBIENT_AND_DIFFUSE, RC_DIFFUSE, RC_EMISSION,
                        RC_OUT_OF_MEMORY, RC_REFLECTION, RC_REFRACTION_INDEX, RC_REPEAT,
                        RC_SHININESS, RC_SPECULAR, RC_SPECULAR_LEVEL, RC_TRANSMITTANCE)
from .accepted import NON_NEGATIVE, Enums
from .entry import api
from .errors import RCError, constant_name
from .names import count, lowest_free_names, names_arg

MATERIAL_COUNT = 512
DIFFUSE_SLOT, NORMAL_SLOT = 0, 1
COLOR_PNAMES = {RC_AMBIENT: ("ambient",), RC_DIFFUSE: ("diffuse",), RC_SPECULAR: ("specular",),
                RC_AMBIENT_AND_DIFFUSE: ("ambient", "diffuse")}
SCALAR_PNAMES = {RC_SHININESS: "shininess", RC_SPECULAR_LEVEL: "specular_level",
                 RC_REFLECTION: "reflection", RC_TRANSMITTANCE: "transmittance",
                 RC_REFRACTION_INDEX: "refraction_index"}

SCALAR_RULES = {RC_SHININESS: NON_NEGATIVE, RC_SPECULAR_LEVEL: NON_NEGATIVE}
"""The scalar material parameters with a rule (the others take any finite value)."""
FACES = Enums.of("face", "RC_FRONT_AND_BACK", doc="rcMaterial* set both sides: one material")
QUERY_FACES = Enums.of("face", "RC_FRONT RC_BACK RC_FRONT_AND_BACK")
SCALAR_PARAMETERS = Enums.of_values("scalar material parameter", SCALAR_PNAMES)
MATERIAL_PARAMETERS = Enums.of_values("material parameter", (*COLOR_PNAMES, RC_EMISSION, *SCALAR_PNAMES),
                                      doc="RC_EMISSION is accepted and ignored")
QUERY_PARAMETERS = Enums.of_values("material parameter", (RC_AMBIENT, RC_DIFFUSE, RC_SPECULAR,
                                                          RC_EMISSION, *SCALAR_PNAMES))


_changes = itertools.count()


class _Stamped:
    """Remembers the rc* call (the provenance label in force) that last set one of its
    fields, so that the upload rcFinish makes of deferred state can name that call."""

    _stamp: tuple[int, str]   # (order of the change, label of the call); not a dataclass field

    def __setattr__(self, name: str, value) -> None:
        object.__setattr__(self, name, value)
        object.__setattr__(self, "_stamp", (next(_changes), label_text(current())))


@dataclass
class TextureSlot(_Stamped):
    """A material's diffuse or normal-map slot: the texture object, its enable and wraps."""

    texture: object = None  # rcapi.textures.TextureObject, None = texture 0 (no image)
    enabled: bool = False
    wrap_s: int = RC_REPEAT
    wrap_t: int = RC_REPEAT


@dataclass
class MaterialState(_Stamped):
    ambient: tuple = (0.2, 0.2, 0.2)
    diffuse: tuple = (0.8, 0.8, 0.8)
    specular: tuple = (0.8, 0.8, 0.8)
    shininess: float = 0.0
    specular_level: float = 0.0
    reflection: float = 0.0
    transmittance: float = 0.0
    refraction_index: float = 1.0
    slots: list = field(default_factory=lambda: [TextureSlot(), TextureSlot()])
    register_diffuse: tuple | None = None
    """The diffuse register when it differs from the API's copy ``diffuse`` (the vendor's
    RC_AMBIENT_AND_DIFFUSE, switch ambient_and_diffuse); None: the same."""

    @property
    def origin(self) -> str:
        """The rc* call that last changed the material or one of its texture slots."""
        return max((self._stamp, *(s._stamp for s in self.slots)))[1]

    def copy(self) -> "MaterialState":
        """A new material from this one's API state (the registers follow the copy)."""
        m = copy.copy(self)
        m.slots = [copy.copy(s) for s in self.slots]
        object.__setattr__(m, "register_diffuse", None)  # keeps the copied change stamp
        return m


class MaterialTable:
    def __init__(self) -> None:
        m0 = MaterialState()
        m0.ambient = m0.diffuse = (1.0, 1.0, 1.0)  # rcColor4f(1, 1, 1, 1) at context creation
        m0.specular = (0.0, 0.0, 0.0)
        self.objects: dict[int, MaterialState] = {0: m0}
        self.current = 0
        self.color = (1.0, 1.0, 1.0, 1.0)

    @property
    def cur(self) -> MaterialState:
        return self.objects[self.current]


def bind(ctx, name: int) -> None:
    mt = ctx.materials
    if not 0 <= name < MATERIAL_COUNT:
        raise RCError(RC_OUT_OF_MEMORY, f"material name {name}: at most {MATERIAL_COUNT - 1}")
    if name not in mt.objects:
        mt.objects[name] = mt.cur.copy()
    mt.current = name
    ctx.textures.on_bind_material(mt.objects[name])


@api
def rcBindMaterial(ctx, material) -> None:
    bind(ctx, args.enum(material, "material"))


@api(on_error=lambda n, *a: [])
def rcGenMaterials(ctx, n, materials=None) -> list[int]:
    mt = ctx.materials
    names = lowest_free_names(mt.objects, count(n), limit=MATERIAL_COUNT)
    for name in names:
        mt.objects[name] = mt.cur.copy()
    if materials is not None:
        args.out(materials, np.array(names, dtype=np.int64))
    return names


@api
def rcDeleteMaterials(ctx, n, materials) -> None:
    mt = ctx.materials
    for name in names_arg(n, materials, "materials"):
        if name != 0 and name in mt.objects:
            del mt.objects[name]
            if mt.current == name:
                bind(ctx, 0)


@api(on_error=0)
def rcIsMaterial(ctx, material) -> int:
    return int(args.enum(material, "material") in ctx.materials.objects)


def _face(face, accepted: Enums = FACES) -> None:
    accepted.check(args.enum(face, "face"))


def _set_scalar(m: MaterialState, pname: int, value: float) -> None:
    if pname in SCALAR_RULES:
        SCALAR_RULES[pname].check(value, f"material parameter {constant_name(pname)} =")
    setattr(m, SCALAR_PNAMES[pname], float(value))


def _materialf(ctx, face, pname, value: float) -> None:
    _face(face)
    pname = SCALAR_PARAMETERS.check(args.enum(pname, "pname"))
    _set_scalar(ctx.materials.cur, pname, value)


@api(accepts={"face": FACES, "pname": SCALAR_PARAMETERS})
def rcMaterialf(ctx, face, pname, param) -> None:
    _materialf(ctx, face, pname, args.number(param, "param"))


@api(accepts={"face": FACES, "pname": SCALAR_PARAMETERS})
def rcMaterialx(ctx, face, pname, param) -> None:
    _materialf(ctx, face, pname, args.fixed(param, "param", unsigned=ctx.compat.has("fixed_unsigned")))


def _materialv(ctx, face, pname, params, kind: str) -> None:
    _face(face)
    pname = MATERIAL_PARAMETERS.check(args.enum(pname, "pname"))
    m = ctx.materials.cur
    unsigned = ctx.compat.has("fixed_unsigned")
    if pname in COLOR_PNAMES:
        rgb = tuple(float(v) for v in args.values(params, 3, kind, unsigned=unsigned))
        if pname == RC_AMBIENT_AND_DIFFUSE and rgb != m.ambient and ctx.compat.has("ambient_and_diffuse"):
            m.ambient, m.register_diffuse = rgb, rgb  # the vendor's short-circuit: its copy stays
            return
        for attr in COLOR_PNAMES[pname]:
            setattr(m, attr, rgb)
        if "diffuse" in COLOR_PNAMES[pname]:
            m.register_diffuse = None
    elif pname == RC_EMISSION:
        args.values(params, 3, kind, unsigned=unsigned)  # accepted and ignored
    else:
        _set_scalar(m, pname, float(args.values(params, 1, kind, unsigned=unsigned)[0]))


@api(accepts={"face": FACES, "pname": MATERIAL_PARAMETERS})
def rcMaterialfv(ctx, face, pname, params) -> None:
    _materialv(ctx, face, pname, params, "f")


@api(accepts={"face": FACES, "pname": MATERIAL_PARAMETERS})
def rcMaterialxv(ctx, face, pname, params) -> None:
    _materialv(ctx, face, pname, params, "x")


def material_values(ctx, face, pname) -> tuple[np.ndarray, bool]:
    """(values, is_colour) of rcGetMaterial*."""
    _face(face, QUERY_FACES)
    pname = QUERY_PARAMETERS.check(args.enum(pname, "pname"))
    m = ctx.materials.cur
    if pname in (RC_AMBIENT, RC_DIFFUSE, RC_SPECULAR):
        return np.array([*getattr(m, COLOR_PNAMES[pname][0]), 1.0]), True
    if pname == RC_EMISSION:
        return np.array([0.0, 0.0, 0.0, 1.0]), True
    return np.array([getattr(m, SCALAR_PNAMES[pname])]), False


def _writes_nothing(ctx, pname) -> bool:
    """rcGetMaterial*(RC_EMISSION) under the ``emission_query`` switch: the vendor writes nothing."""
    return pname == RC_EMISSION and ctx.compat.has("emission_query")


@api(on_error=lambda face, pname, params=None: params,
     accepts={"face": QUERY_FACES, "pname": QUERY_PARAMETERS})
def rcGetMaterialfv(ctx, face, pname, params=None):
    v, _ = material_values(ctx, face, pname)
    if _writes_nothing(ctx, pname):
        return np.zeros(4, np.float32) if params is None else params
    return args.out(params, v.astype(np.float32))


@api(on_error=lambda face, pname, params=None: params,
     accepts={"face": QUERY_FACES, "pname": QUERY_PARAMETERS})
def rcGetMaterialxv(ctx, face, pname, params=None):
    v, _ = material_values(ctx, face, pname)
    if _writes_nothing(ctx, pname):
        return np.zeros(4, np.int32) if params is None else params
    return args.out(params, args.to_fixed(v))


def _color(ctx, rgba) -> None:
    mt = ctx.materials
    mt.color = tuple(float(c) for c in rgba)
    m = mt.cur
    m.ambient = m.diffuse = tuple(mt.color[:3])
    m.specular = (0.0, 0.0, 0.0)
    m.register_diffuse = None


@api
def rcColor4f(ctx, red, green, blue, alpha) -> None:
    _color(ctx, [args.number(c) for c in (red, green, blue, alpha)])


@api
def rcColor4x(ctx, red, green, blue, alpha) -> None:
    _color(ctx, [args.fixed(c, unsigned=ctx.compat.has("fixed_unsigned")) for c in (red, green, blue, alpha)])


@api
def rcColor4ub(ctx, red, green, blue, alpha) -> None:
    _color(ctx, [args.ubyte(c) for c in (red, green, blue, alpha)])

"""Lights (API.md 7): 8 lights with the RayCore parameters (the enum values differ from
GL's, see spec/CONSTANTS.md).

Positions and spot directions are transformed by the modelview current at the call:
positions as GL does (M @ (x, y, z, w): no translation for w = 0), spot directions by the
3x3 part (the vendor adds the translation, a bug). The light type follows the vendor's
rule: w = 0 -> directional (shining from (x, y, z), as in GL, DESIGN 5), else a non-zero
spot direction with an outer cone other than 180 -> spot, else point. Cones are half-angles
in degrees, [0, 90] or 180 (none). The vendor's ways are the switches light_position,
spot_direction, light_default_point and directional (rcapi.compat).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rcddk.scene import DIRECTIONAL, POINT, SPOT, Light

from . import args
from .constants import (RC_AMBIENT, RC_ATTENUATION_RANGE, RC_CONSTANT_ATTENUATION, RC_DIFFUSE,
                        RC_END_ATTENUATION, RC_LIGHT0, RC_LINEAR_ATTENUATION, RC_POSITION,
                        RC_QUADRATIC_ATTENUATION, RC_SPECULAR, RC_SPOT_CUTOFF, RC_SPOT_DIRECTION,
                        RC_SPOT_EXPONENT, RC_SPOT_INNER_CONE, RC_SPOT_OUTER_CONE,
                        RC_START_ATTENUATION)
from .accepted import NON_NEGATIVE, Enums, Rule
from .compat import GL, Profile
from .entry import api
from .errors import constant_name, invalid_value

MAX_LIGHTS = 8
SCALARS = (RC_SPOT_EXPONENT, RC_SPOT_INNER_CONE, RC_SPOT_OUTER_CONE, RC_SPOT_CUTOFF,
           RC_START_ATTENUATION, RC_END_ATTENUATION, RC_CONSTANT_ATTENUATION,
           RC_LINEAR_ATTENUATION, RC_QUADRATIC_ATTENUATION)
VECTORS = {RC_AMBIENT: 4, RC_DIFFUSE: 4, RC_SPECULAR: 4, RC_POSITION: 4, RC_SPOT_DIRECTION: 3,
           RC_ATTENUATION_RANGE: 2}
LIGHTS = Enums.of("light", " ".join(f"RC_LIGHT{i}" for i in range(MAX_LIGHTS)))
SCALAR_PARAMETERS = Enums.of_values("scalar light parameter", SCALARS)
LIGHT_PARAMETERS = Enums.of_values("light parameter", (*VECTORS, *SCALARS))
CONE = Rule("in [0, 90] degrees, or 180 (no cone)", lambda v: 0 <= v <= 90 or v == 180)
SCALAR_RULES = {RC_SPOT_EXPONENT: NON_NEGATIVE, RC_SPOT_INNER_CONE: CONE, RC_SPOT_OUTER_CONE: CONE,
                RC_SPOT_CUTOFF: CONE, RC_START_ATTENUATION: NON_NEGATIVE,
                RC_END_ATTENUATION: NON_NEGATIVE, RC_CONSTANT_ATTENUATION: NON_NEGATIVE,
                RC_LINEAR_ATTENUATION: NON_NEGATIVE, RC_QUADRATIC_ATTENUATION: NON_NEGATIVE}
"""The value each scalar light parameter takes (RC_ATTENUATION_RANGE: both >= 0)."""
VECTOR_MIN = {RC_AMBIENT: 3, RC_DIFFUSE: 3, RC_SPECULAR: 3, RC_POSITION: 4, RC_SPOT_DIRECTION: 3,
              RC_ATTENUATION_RANGE: 2}


@dataclass
class LightState:
    ambient: tuple = (1.0, 1.0, 1.0, 1.0)
    diffuse: tuple = (0.1, 0.1, 0.1, 1.0)
    specular: tuple = (0.0, 0.0, 0.0, 0.0)
    position: tuple = (0.0, 0.0, 1.0, 0.0)  # world space, as stored after the modelview
    direction: tuple = (0.0, 0.0, 0.0)
    exponent: float = 0.0
    inner_cone: float = 0.0
    outer_cone: float = 180.0
    start: float = 0.0
    end: float = 0.0
    weights: tuple = (1.0, 0.0, 0.0)
    touched: bool = False  # a parameter was set (the vendor derives the type from then on)

    def kind(self, compat: Profile = GL) -> int:
        """The light type by the vendor's rule; a light never set is a point light under the
        ``light_default_point`` switch, as in the vendor's code."""
        if not self.touched and compat.has("light_default_point"):
            return POINT
        if self.position[3] == 0:
            return DIRECTIONAL
        if any(self.direction) and self.outer_cone != 180.0:
            return SPOT
        return POINT

    def driver_light(self, compat: Profile = GL) -> Light:
        w = self.weights
        atten = None if (w[0] in (0.0, 1.0) and w[1] == 0 and w[2] == 0) else tuple(w)
        p = self.position
        divide = p[3] not in (0.0, 1.0) and not compat.has("light_position")
        pos = tuple(c / p[3] for c in p[:3]) if divide else p[:3]
        return Light(self.kind(compat), tuple(pos), tuple(self.direction), tuple(self.ambient[:3]),
                     tuple(self.diffuse[:3]), tuple(self.specular[:3]), self.inner_cone,
                     self.outer_cone, self.exponent, atten, self.start, self.end,
                     direction_as_given=compat.has("directional"))


class LightTable:
    def __init__(self) -> None:
        self.lights = [LightState() for _ in range(MAX_LIGHTS)]
        self.enabled_order: list[int] = []  # hardware slots in the order lights were enabled
        self.lighting = False

    def enable(self, i: int, on: bool) -> None:
        if on and i not in self.enabled_order:
            self.enabled_order.append(i)
        elif not on and i in self.enabled_order:
            self.enabled_order.remove(i)

    def driver_lights(self, compat: Profile = GL) -> list[Light]:
        """The lights the device sees; [] means the driver's default light (API.md 7)."""
        if not self.lighting:
            return []
        return [self.lights[i].driver_light(compat) for i in self.enabled_order]


def light_index(light) -> int:
    return LIGHTS.check(args.enum(light, "light")) - RC_LIGHT0


def _check_scalar(pname: int, v: float) -> None:
    SCALAR_RULES[pname].check(v, constant_name(pname))


def _set_scalar(s: LightState, pname: int, v: float) -> None:
    if pname == RC_SPOT_EXPONENT:
        s.exponent = v
    elif pname == RC_SPOT_INNER_CONE:
        s.inner_cone = v
    elif pname in (RC_SPOT_OUTER_CONE, RC_SPOT_CUTOFF):
        s.outer_cone = v
    elif pname == RC_START_ATTENUATION:
        s.start = v
    elif pname == RC_END_ATTENUATION:
        s.end = v
    else:
        w = list(s.weights)
        w[(RC_CONSTANT_ATTENUATION, RC_LINEAR_ATTENUATION, RC_QUADRATIC_ATTENUATION).index(pname)] = v
        s.weights = tuple(w)
    s.touched = True


def _lightf(ctx, light, pname, v: float) -> None:
    pname = args.enum(pname, "pname")
    if pname in SCALARS:
        _check_scalar(pname, v)  # checked before the light index, as the vendor does
    i = light_index(light)
    SCALAR_PARAMETERS.check(pname)
    _set_scalar(ctx.lights.lights[i], pname, v)


@api(accepts={"light": LIGHTS, "pname": SCALAR_PARAMETERS})
def rcLightf(ctx, light, pname, param) -> None:
    _lightf(ctx, light, pname, args.number(param, "param"))


@api(accepts={"light": LIGHTS, "pname": SCALAR_PARAMETERS})
def rcLightx(ctx, light, pname, param) -> None:
    _lightf(ctx, light, pname, args.fixed(param, "param", unsigned=ctx.compat.has("fixed_unsigned")))


def _lightv(ctx, light, pname, params, kind: str) -> None:
    pname = args.enum(pname, "pname")
    unsigned = ctx.compat.has("fixed_unsigned")
    if pname in SCALARS:
        value = float(args.values(params, 1, kind, unsigned=unsigned)[0])
        _check_scalar(pname, value)
        i = light_index(light)
        _set_scalar(ctx.lights.lights[i], pname, value)
        return
    i = light_index(light)
    LIGHT_PARAMETERS.check(pname)
    v = args.values(params, VECTOR_MIN[pname], kind, unsigned=unsigned)
    s = ctx.lights.lights[i]
    mv = ctx.matrices.modelview
    if pname in (RC_AMBIENT, RC_DIFFUSE, RC_SPECULAR):
        full = args.values(params, 4, kind, unsigned=unsigned) if _count(params) >= 4 else np.append(v, 1.0)
        setattr(s, {RC_AMBIENT: "ambient", RC_DIFFUSE: "diffuse", RC_SPECULAR: "specular"}[pname],
                tuple(float(c) for c in full))
    elif pname in (RC_POSITION, RC_SPOT_DIRECTION):
        as_point = ctx.compat.has("light_position" if pname == RC_POSITION else "spot_direction")
        if as_point:  # the vendor: xyz as a point (translation added), a position's w copied
            world = np.append((mv @ np.append(v[:3], 1.0))[:3], v[3:])
        else:
            world = mv @ v if pname == RC_POSITION else mv[:3, :3] @ v
        if not args.finite(world):
            raise invalid_value(f"light {'position' if pname == RC_POSITION else 'direction'} "
                                f"{tuple(v.tolist())} is not finite after the modelview")
        if pname == RC_POSITION:
            s.position = tuple(world.tolist())
        else:
            s.direction = tuple(world.tolist())
    else:  # RC_ATTENUATION_RANGE
        for c in v[:2].tolist():
            NON_NEGATIVE.check(c, "RC_ATTENUATION_RANGE value")
        s.start, s.end = float(v[0]), float(v[1])
    s.touched = True


def _count(params) -> int:
    try:
        return len(params) if not isinstance(params, (bytes, bytearray)) else len(params) // 4
    except TypeError:
        return 0


@api(accepts={"light": LIGHTS, "pname": LIGHT_PARAMETERS})
def rcLightfv(ctx, light, pname, params) -> None:
    _lightv(ctx, light, pname, params, "f")


@api(accepts={"light": LIGHTS, "pname": LIGHT_PARAMETERS})
def rcLightxv(ctx, light, pname, params) -> None:
    _lightv(ctx, light, pname, params, "x")


def light_values(ctx, light, pname) -> np.ndarray:
    i = light_index(light)
    pname = args.enum(pname, "pname")
    s = ctx.lights.lights[i]
    table = {RC_AMBIENT: s.ambient, RC_DIFFUSE: s.diffuse, RC_SPECULAR: s.specular,
             RC_POSITION: s.position, RC_SPOT_DIRECTION: s.direction,
             RC_SPOT_EXPONENT: (s.exponent,), RC_SPOT_INNER_CONE: (s.inner_cone,),
             RC_SPOT_OUTER_CONE: (s.outer_cone,), RC_SPOT_CUTOFF: (s.outer_cone,),
             RC_ATTENUATION_RANGE: (s.start, s.end), RC_START_ATTENUATION: (s.start,),
             RC_END_ATTENUATION: (s.end,), RC_CONSTANT_ATTENUATION: (s.weights[0],),
             RC_LINEAR_ATTENUATION: (s.weights[1],), RC_QUADRATIC_ATTENUATION: (s.weights[2],)}
    return np.array(table[LIGHT_PARAMETERS.check(pname)], dtype=np.float64)


@api(on_error=lambda light, pname, params=None: params,
     accepts={"light": LIGHTS, "pname": LIGHT_PARAMETERS})
def rcGetLightfv(ctx, light, pname, params=None):
    return args.out(params, light_values(ctx, light, pname).astype(np.float32))


@api(on_error=lambda light, pname, params=None: params,
     accepts={"light": LIGHTS, "pname": LIGHT_PARAMETERS})
def rcGetLightxv(ctx, light, pname, params=None):
    return args.out(params, args.to_fixed(light_values(ctx, light, pname)))

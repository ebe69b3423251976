"""Convention profiles (DESIGN 9): ``gl`` (the default) and ``vendor``, as sets of named switches.

Where the vendor's SDK behaves differently from GL for a valid program (docs/api.md, "Where
we differ from the vendor code"), the difference is one switch declared here: its name,
what GL does, what the vendor does (from the fact sheets), and the one layer that applies
it. A profile is a set of switches: ``gl`` has none, ``vendor`` has every one, and a user
takes single switches as ``vendor,-lookat`` (vendor without one) or ``gl,+pixel_corners``
(gl with one). The switches of layer ``rcddk`` reach the driver kit as fields of the scene
description it is handed (``Camera``, ``Light``, ``Material``) and are applied by its
encoders; none reaches the device model, which renders whatever the registers say.

A context takes its profile from ``Context(..., compat=...)``, else the device URL's
``?compat=`` (a host option: the transport keeps it, the device never sees it), else the
``RC_COMPAT`` environment variable, else ``gl`` (the order ``precision`` follows).
``rcGetString(RC_COMPAT_PROFILE)`` names the profile in force, in the canonical form
``Profile.name`` gives. ``python -m rcapi.reference compat`` prints the table of docs/api.md.
"""
from __future__ import annotations

import os
from dataclasses import dataclass

COMPAT_ENV = "RC_COMPAT"
RCAPI, RCDDK = "rcapi", "rcddk"
TEST_MODULE = "tests/rcapi/test_compat_switches.py"


@dataclass(frozen=True)
class Switch:
    """One difference: ``gl`` and ``vendor`` say what each does, ``layer`` applies it."""

    name: str
    layer: str
    gl: str
    vendor: str

    @property
    def test(self) -> str:
        """The test that pins the switch (one per switch, named after it)."""
        return f"{TEST_MODULE}::test_{self.name}"


SWITCHES: tuple[Switch, ...] = (
    Switch("pixel_corners", RCDDK, "primary rays through pixel centres",
           "primary rays through pixel corners (CONTROL.start without the half pixel): the image "
           "moves half a pixel right and down"),
    Switch("lookat", RCDDK, "rcuLookAt's basis made orthonormal (up = back x right), as gluLookAt",
           "basis1 = normalize(up) as given: a skewed camera when up is not perpendicular to the "
           "view direction"),
    Switch("directional", RCDDK, "a w = 0 light shines from its position (x, y, z); the driver "
           "programs the direction from it and a reference point behind the scene",
           "the direction register is RC_SPOT_DIRECTION (normalised) and the position register the "
           "stored position, a plane behind which nothing is lit: a GL-style light gives ambient only"),
    Switch("fixed_unsigned", RCAPI, "RCfixed arguments, parameter arrays and RC_FIXED vertex arrays "
           "are signed S15.16", "the 32-bit pattern is read unsigned: -1.0 (0xFFFF0000) is 65535.0"),
    Switch("fixed_texcoords", RCAPI, "RC_FIXED texture coordinates are S15.16 (x 2^-16)",
           "the word is taken as an integer, unscaled: 0x10000 is 65536.0"),
    Switch("byte_unsigned", RCAPI, "RC_BYTE vertex and texture-coordinate arrays are signed",
           "read as unsigned bytes (RCbyte is unsigned char): -1 is 255"),
    Switch("normals_float", RCAPI, "normal arrays are read as their type, integers normalised as GL "
           "does", "3 float32 per vertex whatever the type (the stride default still from the type)"),
    Switch("flat_normal_y", RCAPI, "a triangle without a normal array gets (v1 - v0) x (v2 - v0)",
           "the cross product with its y component negated"),
    Switch("light_position", RCAPI, "RC_POSITION goes through the modelview as GL does (no "
           "translation for w = 0; w other than 0, 1 divided out)",
           "xyz transformed as a point whatever w (translation applied), w copied, never divided"),
    Switch("spot_direction", RCAPI, "RC_SPOT_DIRECTION goes through the modelview's 3x3 part",
           "transformed as a point: the modelview's translation is added"),
    Switch("light_default_point", RCAPI, "a light's type always follows w (w = 0: directional), so "
           "an untouched light is directional from +z", "a light none of whose parameters was ever "
           "set is a point light at (0, 0, 1)"),
    Switch("texture_matrix", RCAPI, "the full texture matrix applied to (s, t, 0, 1), divided by q",
           "only the 2x2 part, in sequence: s' = m0 s + m4 t, then t' = m1 s' + m5 t"),
    Switch("palette", RCAPI, "skinned vertices are sum w_i P_i v; normals sum w_i P_i^-T n",
           "P = sum w_i P_i applied after the modelview (P M v when M is invertible, else P v); "
           "normals P^-T M^-T n"),
    Switch("weights_float", RCAPI, "RC_FIXED weights are S15.16", "weights are always read as float32"),
    Switch("singular_modelview", RCAPI, "a singular modelview still transforms positions (normals by "
           "its cofactors)", "positions and normals are used untransformed"),
    Switch("buffer_pointer_reset", RCAPI, "an array sourced from a buffer keeps reading it after "
           "rcBindBuffer(target, 0) or rcBufferData", "both reset every array sourced from that buffer "
           "to NULL (the next draw draws nothing until rc*Pointer is called again)"),
    Switch("buffer_null_data", RCAPI, "rcBufferData with NULL data makes a zeroed store (the spec)",
           "RC_INVALID_VALUE, nothing changes"),
    Switch("element_offset_zero", RCAPI, "with an element buffer bound, indices offset 0 is the "
           "store's start", "offset 0 is a NULL pointer: RC_INVALID_OPERATION, nothing is drawn"),
    Switch("array_sizes", RCAPI, "vertex and texture-coordinate arrays take sizes 2, 3, 4 (GL)",
           "vertex size 3 only, texture-coordinate size 2 only, else RC_INVALID_VALUE"),
    Switch("teximage_null", RCAPI, "rcTexImage2D with NULL pixels checks everything and gives the "
           "texture a black image", "returns silently after the target and format checks: the "
           "texture is unchanged"),
    Switch("ambient_and_diffuse", RCAPI, "RC_AMBIENT_AND_DIFFUSE sets both colours",
           "when the ambient changes, the API's copy of the diffuse is not updated (the register is): "
           "rcGetMaterial(RC_DIFFUSE), the shadow-transmit record and materials copied from it keep "
           "the old diffuse"),
    Switch("finish_skip", RCAPI, "rcFinish always renders",
           "rcFinish does nothing unless triangles were drawn since the last one (the first always "
           "renders; the framework's swap, as eglSwapBuffers, lets the next one render)"),
    Switch("depth_bounce", RCAPI, "the depth bounce starts at 10 (the spec)",
           "starts at 0, the vendor's uninitialised member on a fresh heap (primary rays only); the "
           "vendor's framework, ours too, calls rcDepthBounce(10)"),
    Switch("matrix_query", RCAPI, "RC_*_MATRIX queries return the current matrix",
           "they return the stack slot at the current depth: zeros until a pop restored it"),
    Switch("clear_value_query", RCAPI, "RC_COLOR_CLEAR_VALUE gives r, g, b, a in params[0..3]",
           "r, g, b in params[0..2], alpha in params[4], params[3] untouched (5 values)"),
    Switch("current_color_query", RCAPI, "RC_CURRENT_COLOR returns the stored values",
           "rcGetFloatv / rcGetFixedv give -1 for a negative component"),
    Switch("emission_query", RCAPI, "rcGetMaterial*(RC_EMISSION) gives (0, 0, 0, 1)",
           "writes nothing: the output array is unchanged (a new one is zeros)"),
)
BY_NAME = {s.name: s for s in SWITCHES}
PROFILES: dict[str, frozenset[str]] = {"gl": frozenset(), "vendor": frozenset(BY_NAME)}

SAME_IN_BOTH: tuple[tuple[str, str], ...] = (
    ("a short parameter array (rcLightfv, rcMaterialfv, rcLoadMatrixf, ...)",
     "the vendor reads past its end; RC_INVALID_VALUE in both profiles"),
    ("rcDrawArrays / rcDrawElements with a bad mode",
     "the vendor records the error and calls a null draw routine; RC_INVALID_ENUM, nothing drawn"),
    ("rcDrawArrays with first < 0, arrays too short for the draw (also a narrow normal array read as "
     "floats under normals_float)", "the vendor reads outside the arrays; RC_INVALID_VALUE, nothing drawn"),
    ("rcGetBufferParameteriv with a bad target",
     "the vendor records the error and goes on; RC_INVALID_ENUM, nothing written"),
    ("rcTexImage2D with a bad type", "the vendor destroys the texture storage first; RC_INVALID_ENUM, "
     "the texture is unchanged"),
    ("rcFinish between rcStaticSceneBegin and rcStaticSceneEnd", "the vendor abandons the pending static "
     "scene and renders; RC_INVALID_OPERATION, nothing else"),
    ("rcuLookAt with eye = centre or up parallel to the view", "the vendor divides by zero; "
     "RC_INVALID_VALUE"),
    ("negative attenuation weights", "the spec's RC_INVALID_VALUE (the vendor accepts them)"),
    ("a viewport dimension over 2048, or not a multiple of 8", "the vendor checks only the product and "
     "the device needs multiples of 8; any 1..2048, larger RC_INVALID_VALUE"),
    ("rcReadPixels", "this project's readback in both (the vendor answers RC_INVALID_OPERATION)"),
    ("secondary rays that miss", "the device model adds the background (DESIGN 5); the vendor's emulator "
     "drops the pixel's colour: no register says which, so it is no switch"),
    ("RC_RENDERING_HINT", "programs the OPTION bits as API.md says in both; the vendor's emulator ignores "
     "them, the device model renders super sampling (a device matter, no switch)"),
)
"""Vendor differences on error paths or below the registers: the project's behaviour in both."""


@dataclass(frozen=True)
class Profile:
    """A set of switch names; ``has`` answers for a declared switch (KeyError for any other)."""

    switches: frozenset[str] = frozenset()

    def has(self, name: str) -> bool:
        if name not in BY_NAME:
            raise KeyError(f"no compat switch {name!r}; the switches: {', '.join(BY_NAME)}")
        return name in self.switches

    @property
    def name(self) -> str:
        """Canonical text: a profile's name, or the nearer profile with the switches added
        (``+``) or taken away (``-``), in declaration order."""
        best = min(PROFILES, key=lambda p: (len(PROFILES[p] ^ self.switches), p != "gl"))
        base = PROFILES[best]
        diff = [("-" if s.name in base else "+") + s.name for s in SWITCHES
                if (s.name in base) != (s.name in self.switches)]
        return ",".join([best, *diff])


def _accepted() -> str:
    return (f"expected a profile ({', '.join(PROFILES)}) optionally followed by ,+SWITCH (or "
            f",SWITCH) and ,-SWITCH items; the switches: {', '.join(BY_NAME)}")


def parse(text: str, what: str = "compat") -> Profile:
    """The profile ``text`` names (``vendor``, ``gl,+pixel_corners``, ``vendor,-lookat,-palette``);
    ValueError listing the accepted profiles and switches for anything else. An item without
    a sign adds its switch (``gl,lookat``): a URL query decodes ``+`` as a space, so
    ``?compat=gl,+lookat`` arrives as ``gl, lookat`` and means the same."""
    if not isinstance(text, str):
        raise TypeError(f"{what} must be a string such as 'vendor', not {type(text).__name__}")
    items = [t.strip() for t in text.split(",")]
    if items[0] not in PROFILES:
        raise ValueError(f"{what} {text!r}: unknown profile {items[0]!r}; {_accepted()}")
    on = set(PROFILES[items[0]])
    signed = [t if t[:1] in "+-" else "+" + t for t in items[1:]]
    bad = [t for t, s in zip(items[1:], signed) if s[1:] not in BY_NAME]
    if bad:
        raise ValueError(f"{what} {text!r}: unknown item{'s' if len(bad) > 1 else ''} "
                         f"{', '.join(repr(b) for b in bad)}; {_accepted()}")
    for t in signed:
        (on.add if t[0] == "+" else on.discard)(t[1:])
    return Profile(frozenset(on))


def choose(asked: str | None, url_value: str | None) -> Profile:
    """The context's profile: the argument, else the URL's ``?compat=``, else RC_COMPAT, else gl."""
    if asked is not None:
        return parse(asked)
    if url_value is not None:
        return parse(url_value, "device URL ?compat=")
    env = os.environ.get(COMPAT_ENV)
    return parse(env, COMPAT_ENV) if env else Profile()


GL = Profile()
VENDOR = Profile(PROFILES["vendor"])


def table_markdown() -> str:
    """The switch table of docs/api.md, then the differences kept the same in both profiles."""
    out = ["| switch | GL (`gl`, the default) | vendor (`vendor`) | applied in | pinned by |",
           "|---|---|---|---|---|"]
    out += [f"| `{s.name}` | {s.gl} | {s.vendor} | `{s.layer}` | `{s.test}` |" for s in SWITCHES]
    out += ["", "| the same in both profiles | why |", "|---|---|"]
    out += [f"| {what} | {why} |" for what, why in SAME_IN_BOTH]
    return "\n".join(out)

"""docs/reference.md, generated: ``python -m rcapi.reference > docs/reference.md``; and the
switch table of docs/api.md: ``python -m rcapi.reference compat`` (rcapi.compat).

Every fact comes from what the API checks and holds: the enum names each parameter accepts
from the declarations the checks use (``rcapi.accepted``, ``@api(accepts=...)``), the
pnames of the getters and the names of rcGetString by asking a fresh context for every
RC_* constant, the initial state by reading it back from a fresh context, the numeric
limits from the constants the checks compare with. tests/rcapi/test_reference.py fails when
docs/reference.md differs from this output.
"""
from __future__ import annotations

import inspect
import sys
from typing import Callable, Iterable

import numpy as np

from rcddk.scene import MIN_DIST_DEFAULT, MIN_DIST_RANGE

from . import arrays, buffers, camera, compat, constants, lights, materials, matrices, names, options, textures
from .accepted import LISTED, Enums
from .constants import RC_NO_ERROR
from .entry import ACCEPTS, REGISTRY
from .unimplemented import UNIMPLEMENTED

GROUPS = (
    ("Viewing", "camera"), ("Matrices and the OES matrix palette", "matrices"),
    ("Client arrays", "arrays"), ("Buffer objects", "buffers"), ("Drawing", "draw"),
    ("Materials", "materials"), ("Textures", "textures"), ("Lights", "lights"),
    ("Capabilities, hints and options", "options"), ("Scene, frame and readback", "frame"),
    ("Queries and errors", "queries"),
)
LIMITS: tuple[tuple[str, str, object], ...] = (
    ("rcViewport width, height", "0 .. n each, else RC_INVALID_VALUE", camera.MAX_VIEWPORT),
    ("rcTexImage2D width, height", "powers of two in [16, n], else RC_INVALID_VALUE",
     textures.MAX_SIZE),
    ("material names (rcBindMaterial, rcGenMaterials)", "0 .. n - 1, else RC_OUT_OF_MEMORY",
     materials.MATERIAL_COUNT),
    ("buffer and texture names", "1 .. n - 1 (RCuint); more asked than free: RC_OUT_OF_MEMORY",
     names.NAME_LIMIT),
    ("rcBufferData size", "1 .. n bytes, larger: RC_OUT_OF_MEMORY, <= 0: RC_INVALID_VALUE",
     buffers.MAX_BUFFER_SIZE),
    ("matrix stack depth (rcPushMatrix)", "at most n, else RC_STACK_OVERFLOW; rcPopMatrix at "
     "depth 1: RC_STACK_UNDERFLOW", matrices.MAX_STACK_DEPTH),
    ("rcCurrentPaletteMatrixOES index", "0 .. n - 1, else RC_INVALID_VALUE", matrices.PALETTE_SIZE),
    ("lights", "RC_LIGHT0 .. RC_LIGHT(n - 1)", lights.MAX_LIGHTS),
    ("rcDepthBounce value", "clamped to 0 .. n (no error)", options.MAX_DEPTH_BOUNCE),
    ("rcMinDistance distance", "within [2^-62, n] (the f24 range), else RC_INVALID_VALUE; the "
     f"device keeps the power of two at or below it; default {MIN_DIST_DEFAULT!r} (2^-15)",
     MIN_DIST_RANGE[1]),
)


def _signature(name: str) -> str:
    params = list(inspect.signature(inspect.unwrap(REGISTRY[name])).parameters.values())[1:]
    return f"{name}({', '.join(str(p) for p in params)})"


def _summary(name: str) -> str:
    doc = inspect.getdoc(inspect.unwrap(REGISTRY[name])) or ""
    return " ".join(doc.split("\n\n")[0].split())


def _names(values: Iterable[int]) -> str:
    """Each value's RC_* names (several when constants share the value)."""
    by_value: dict[int, list[str]] = {}
    for n, v in vars(constants).items():
        if n.startswith("RC_") and isinstance(v, int):
            by_value.setdefault(v, []).append(n)
    return ", ".join("`" + " / ".join(by_value[v]) + "`" for v in values)


def _declared(accepted) -> list[Enums]:
    """A parameter's kinds: one, or one per value of another parameter (rcHint's modes)."""
    return list(accepted.values()) if isinstance(accepted, dict) else [accepted]


def _kinds() -> list[Enums]:
    seen: dict[tuple, Enums] = {}
    for accepts in ACCEPTS.values():
        for accepted in accepts.values():
            for e in _declared(accepted):
                seen.setdefault((e.kind, e.names), e)
    return sorted(seen.values(), key=lambda e: (e.kind, e.names))


def _anchor(e: Enums, kinds: list[Enums]) -> str:
    same = [k for k in kinds if k.kind == e.kind]
    suffix = f" ({same.index(e) + 1})" if len(same) > 1 else ""
    return f"{e.kind}{suffix}"


def _accepts(e: Enums, kinds: list[Enums]) -> str:
    """A parameter's accepted names inline when few, else a link to its kind."""
    anchor = _anchor(e, kinds)
    shown = ", ".join(f"`{n}`" for n in e.names) if len(e.names) <= LISTED else \
        f"[{anchor}](#{_slug(anchor)})"
    return f"{shown}, else `{e.error_name}`"


def _probe(call: Callable[[int], object], ctx) -> list[int]:
    """The RC_* values ``call`` accepts on ``ctx`` (no error recorded), in value order."""
    out = []
    for v in sorted({v for n, v in vars(constants).items() if n.startswith("RC_") and isinstance(v, int)}):
        call(v)
        if ctx.rcGetError() == RC_NO_ERROR:
            out.append(v)
    return out


def _fmt(values) -> str:
    a = np.asarray(values, dtype=np.float64).ravel()
    return ", ".join(f"{v:g}" for v in a.tolist())


def _state_rows(ctx) -> list[str]:
    rows = []
    for v in _probe(lambda p: ctx.rcGetFloatv(p), ctx):
        rows.append(f"| {_names([v])} | {_fmt(ctx.rcGetFloatv(v))} |")
    return rows


def markdown() -> str:
    from .context import Context  # a fresh context without a device: the initial state
    ctx = Context(64, 48, render=False, error_checking=False)
    kinds = _kinds()
    out = [
        "# rc* reference",
        "",
        "Generated by `python -m rcapi.reference > docs/reference.md` from the tables the API",
        "checks its arguments with; tests/rcapi/test_reference.py fails when this file is stale.",
        "The conventions (errors, Python types, the dtype rule, the number variants) are in",
        "[api.md](api.md), a first scene in [guide.md](guide.md), what the vendor's fact sheets",
        "say in [factsheets.md](factsheets.md).",
        "",
        "Every function checks everything before it changes anything: a bad argument records",
        "the error code named here (or raises `rcapi.RCError` with error checking on) and the",
        "call changes no state. An integer that is no accepted enum is the error of its",
        "parameter's kind, below; a string, a float or a list where an enum goes is a",
        "`TypeError`. Float arguments must be finite within float32's range, else",
        "`RC_INVALID_VALUE`.",
        "",
        "## Functions",
    ]
    for title, module in GROUPS:
        fns = sorted(n for n, f in REGISTRY.items()
                     if f.__module__ == f"rcapi.{module}" and n not in UNIMPLEMENTED)
        out += ["", f"### {title}", ""]
        for n in fns:
            line = f"* `{_signature(n)}`"
            summary = _summary(n)
            if summary:
                line += f": {summary}"
            out.append(line)
            for param, accepted in ACCEPTS.get(n, {}).items():
                if isinstance(accepted, dict):
                    out.append(f"  * `{param}`, per {_names(accepted)}:")
                    out += [f"    * {_names([k])}: {_accepts(e, kinds)}" for k, e in accepted.items()]
                else:
                    out.append(f"  * `{param}`: {_accepts(accepted, kinds)}")
    out += ["", "### Not implemented", "",
            "Each records `RC_INVALID_OPERATION` and does nothing, whatever its arguments: "
            + ", ".join(f"`{n}`" for n in sorted(UNIMPLEMENTED)) + "."]
    out += ["", "## Parameter kinds", "",
            "The values each kind accepts, in the order they are declared."]
    for e in kinds:
        out += ["", f"### {_anchor(e, kinds)}", "", f"Otherwise `{e.error_name}`. "
                + ", ".join(f"`{n}`" for n in e.names) + "." + (f" {e.doc[0].upper()}{e.doc[1:]}." if e.doc else "")]
    out += ["", "### Array types and sizes", "",
            "| array | sizes | types |", "|---|---|---|"]
    for which, kind in arrays.KINDS.items():
        sizes = f"{kind.sizes[0]} .. {kind.sizes[-1]}" if len(kind.sizes) > 3 else \
            ", ".join(str(s) for s in kind.sizes)
        out.append(f"| {_names([which])} | {sizes} | {', '.join(f'`{n}`' for n in kind.types.names)} |")
    out += ["", "A size the array does not take is `RC_INVALID_VALUE`, a type `RC_INVALID_ENUM`,",
            "a negative stride `RC_INVALID_VALUE`."]
    out += ["", "## Parameter values", "",
            "Scalar parameters with a rule; any other value is `RC_INVALID_VALUE`. The others take",
            "any finite value.", "", "| function | pname | value |", "|---|---|---|"]
    for family, rules in (("rcLight*", lights.SCALAR_RULES), ("rcMaterial*", materials.SCALAR_RULES)):
        out += [f"| `{family}` | {_names([pname])} | {rule.text} |" for pname, rule in rules.items()]
    out += ["", "## Limits", "", "| what | rule | n |", "|---|---|---|"]
    out += [f"| {what} | {rule} | {n:g} |" if isinstance(n, float) else f"| {what} | {rule} | {n} |"
            for what, rule, n in LIMITS]
    out += ["", "## rcGetString names", "", "| name | value at context creation |", "|---|---|"]
    out += [f"| {_names([v])} | `{ctx.rcGetString(v)!r}` |" for v in _probe(ctx.rcGetString, ctx)]
    out += ["", "## Convention profiles", "",
            "`Context(..., compat=...)`, `?compat=` on the device URL or `RC_COMPAT` (in that order;",
            "default `gl`) take a profile, " + ", ".join(f"`{p}`" for p in compat.PROFILES)
            + ", optionally followed by `,+SWITCH` / `,-SWITCH` items; anything else is a `ValueError`",
            "listing these. The switches (what each does: [api.md](api.md), the vendor profile):",
            ", ".join(f"`{s.name}`" for s in compat.SWITCHES) + "."]
    out += ["", "## Getter pnames and the initial state", "",
            "The pnames `rcGetBooleanv`, `rcGetIntegerv`, `rcGetFloatv` and `rcGetFixedv` accept",
            "(any other is `RC_INVALID_ENUM`), with what `rcGetFloatv` returns in a new context.",
            "", "| pname | initial value |", "|---|---|"]
    out += _state_rows(ctx)
    out += ["", "## Initial light, material and texture state", "",
            "| query | initial value |", "|---|---|"]
    per_light = {n: [_fmt(ctx.rcGetLightfv(light, p)) for p in lights.LIGHT_PARAMETERS]
                 for n, light in zip(lights.LIGHTS.names, lights.LIGHTS)}
    same = len({tuple(v) for v in per_light.values()}) == 1
    for lname, values in list(per_light.items())[:1] if same else per_light.items():
        shown = "RC_LIGHTi (every light)" if same else lname
        out += [f"| `rcGetLightfv({shown}, {p})` | {v} |"
                for p, v in zip(lights.LIGHT_PARAMETERS.names, values)]
    for p in materials.QUERY_PARAMETERS:
        out.append(f"| `rcGetMaterialfv(RC_FRONT_AND_BACK, {_names([p])[1:-1]})` | "
                   f"{_fmt(ctx.rcGetMaterialfv(constants.RC_FRONT_AND_BACK, p))} |")
    for p in textures.PARAMETERS:
        v = int(ctx.rcGetTexParameteriv(constants.RC_TEXTURE_2D, p)[0])
        shown = _names([v]) if p != constants.RC_GENERATE_MIPMAP else str(v)
        out.append(f"| `rcGetTexParameteriv(RC_TEXTURE_2D, {_names([p])[1:-1]})` | {shown} |")
    out += ["", "Capabilities at context creation (`rcIsEnabled`): "
            + ", ".join(f"`{n}` {'on' if ctx.rcIsEnabled(c) else 'off'}"
                        for n, c in zip(options.ENABLED_QUERIES.names, options.ENABLED_QUERIES)) + "."]
    ctx.close()
    return "\n".join(out) + "\n"


def _slug(title: str) -> str:
    """The anchor GitHub-flavoured Markdown gives a heading."""
    keep = "".join(c for c in title.lower() if c.isalnum() or c in " -_")
    return keep.replace(" ", "-")


def main(argv: list[str] | None = None) -> None:
    """The reference; with ``compat``, the switch table of docs/api.md (rcapi.compat)."""
    what = (sys.argv[1:] if argv is None else argv) or ["reference"]
    if what not in (["reference"], ["compat"]):
        raise SystemExit("usage: python -m rcapi.reference [compat]")
    sys.stdout.write(markdown() if what == ["reference"] else compat.table_markdown() + "\n")


if __name__ == "__main__":
    main()

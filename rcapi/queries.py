"""Queries (API.md 10): rcGetError, rcGetString and the rcGet*v state queries."""
from __future__ import annotations

from . import args
from .constants import RC_EXTENSIONS, RC_RENDERER, RC_VENDOR, RC_VERSION
from .entry import api
from .errors import invalid_enum

STRINGS = {RC_VENDOR: "Siliconarts Inc.", RC_RENDERER: "RayCore", RC_VERSION: "RayCore API 1.0",
           RC_EXTENSIONS: ""}


@api
def rcGetError(ctx) -> int:
    return ctx.errors.take()


@api
def rcGetString(ctx, name) -> str | None:
    name = args.enum(name, "name")
    if name not in STRINGS:
        raise invalid_enum(f"string name {name:#x}")
    return STRINGS[name]

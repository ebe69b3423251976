"""The ways the units are compiled.

``kernel``: a per-ray function compiled on its own (cache=True) without numba's reference
counting (``_nrt=False``): such functions allocate nothing, they only read and write the
arrays they are given, and with reference counting every call pays an atomic incref/decref
per array argument, many times the cost of a traversal call of a ray that misses.
``helper``: a small function. On the per-ray path (the modules in ``INLINED``: ray
generation, traversal, hit point, secondary rays, framebuffer, the pipeline's own) it is
inlined into its caller at numba IR level; elsewhere (shading, textures, shadow factors:
once per hit and light) it is compiled once per signature, without reference counting, and
called: numba-level inlining re-types a helper at every call site, which made shade_hit
the bulk of a cold start. The split keeps the speed of inlining everything (within the
noise) at close to the cold start of inlining nothing; the measurements are in
docs/performance.md.
Only ``pipeline.render_tiles`` allocates (per-tile scratch arrays) and keeps the runtime.
"""
from numba import njit

INLINED = frozenset({"raygen", "traversal", "hitpoint", "secondary", "framebuffer", "pipeline"})
"""Modules (last name component) whose helpers are inlined."""

kernel = njit(cache=True, _nrt=False)
_inline = njit(cache=True, inline="always")
_called = njit(cache=True, _nrt=False)


def helper(fn):
    """Decorator of the units' small functions (see the module docstring)."""
    if fn.__module__.rsplit(".", 1)[-1] in INLINED:
        return _inline(fn)
    return _called(fn)

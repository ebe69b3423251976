"""The two ways the units are compiled.

``kernel``: a per-ray function compiled on its own (cache=True) without numba's reference
counting (``_nrt=False``): such functions allocate nothing, they only read and write the
arrays they are given, and without it every call paid an atomic incref/decref per array
argument (measured: 270 ns -> 20 ns per traversal call of a ray that misses).
``helper``: a small function inlined into its caller at numba IR level.
Only ``pipeline.render_frame`` allocates (per-tile scratch arrays) and keeps the runtime.
"""
from numba import njit

kernel = njit(cache=True, _nrt=False)
helper = njit(cache=True, inline="always")

"""rcdevice_sim: the software RayCore 1000 -- registers, memory and the pipeline units in numba.

It imports nothing of the project but ``rchal.spec`` (the register map and memory formats)
and the support package ``rcsdk``: the numba cache folder is chosen first
(``rcsdk.jitcache``: before any kernel's ``@njit(cache=True)`` decoration runs), and the
compile line (``rcsdk.jitnotice``) is told what the device's compiles are.
"""
from rcsdk.jitcache import configure as _configure_jit_cache

_configure_jit_cache()

from rcsdk.jitnotice import describe as _describe  # noqa: E402
from .warmup import describe_kernels as _describe_kernels  # noqa: E402

_describe("rcdevice_sim", _describe_kernels)

from .device import Device  # noqa: E402

__all__ = ["Device"]

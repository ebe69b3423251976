"""The module-level rc* / rcu* functions: each registered entry point on the calling thread's
current context. Importing the modules of the entry points registers them."""
from __future__ import annotations

from . import (arrays, buffers, camera, draw, frame, lights, materials, matrices,  # noqa: F401
               options, queries, textures, unimplemented)
from .entry import REGISTRY, current


def _module_function(name: str, bound):
    def fn(*args, **kwargs):
        return bound(current(), *args, **kwargs)
    fn.__name__ = fn.__qualname__ = name
    fn.__doc__ = bound.__doc__
    fn.__module__ = __name__
    return fn


for _name, _bound in sorted(REGISTRY.items()):
    globals()[_name] = _module_function(_name, _bound)

__all__ = sorted(REGISTRY)

"""The module-level rc* / rcu* functions: each registered entry point on the current context."""
from __future__ import annotations

from . import (arrays, buffers, camera, draw, frame, lights, materials, matrices,  # noqa: F401
               options, queries, textures)
from .entry import REGISTRY, current

try:  # the stubs of unimplemented functions, when present
    from . import unimplemented  # noqa: F401
except ImportError:  # pragma: no cover
    pass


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

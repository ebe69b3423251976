"""rcddk: the driver kit -- scene description, SAH kd tree, encoders, device heap, frames.

The numba cache folder is chosen first (``rcsdk.jitcache``: before any of the kd-tree
builder's ``@njit(cache=True)`` decorations run), and the compile line (``rcsdk.jitnotice``)
is told what the package's compiles are.
"""
from rcsdk.jitcache import configure as _configure_jit_cache

_configure_jit_cache()

from rcsdk.jitnotice import describe as _describe  # noqa: E402

_describe("rcddk", lambda dispatcher, args: "the kd-tree builder")

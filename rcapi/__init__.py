"""rcapi: the RayCore API (OpenGL ES 1.1-like rc* functions) over the driver kit.

``from rcapi import *`` gives every rc* / rcu* function (acting on the current context)
and every RC_* constant with the vendor's names and values. ``rcapi.Context`` makes a
context of a given size on a given device; ``rcapi.RCFramework`` is the vendor's sample
framework (subclass it, override on_initialize / on_draw). See docs/api.md.
"""
from . import constants as _constants
from .constants import *  # noqa: F401,F403
from .functions import *  # noqa: F401,F403
from .functions import __all__ as _functions
from .context import Context
from .framework import FrameLog, RCFramework, RCFrameworkError, RunLog
from .errors import RCError
from .entry import ContextClosed
from .entry import current as current_context

__all__ = [n for n in dir(_constants) if n.startswith("RC_")] + list(_functions) + [
    "Context", "ContextClosed", "FrameLog", "RCError", "RCFramework", "RCFrameworkError", "RunLog", "current_context"]

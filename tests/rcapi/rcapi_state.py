"""Helpers of the rcapi tests: a comparable snapshot of a context's state, error checks."""
import numpy as np

from rcapi.constants import RC_NO_ERROR


def snapshot(ctx):
    """A comparable picture of every piece of API state of a context."""
    def conv(v, depth=0):
        if depth > 6:
            return repr(v)
        if isinstance(v, np.ndarray):
            return ("nd", v.shape, v.tobytes())
        if isinstance(v, (bytes, bytearray)):
            return bytes(v)
        if isinstance(v, dict):
            return tuple(sorted((k, conv(x, depth + 1)) for k, x in v.items()))
        if isinstance(v, (list, tuple)):
            return tuple(conv(x, depth + 1) for x in v)
        if hasattr(v, "__dict__") and not isinstance(v, type):
            return (type(v).__name__,) + tuple(sorted((k, conv(x, depth + 1) if k not in ("pointer", "kind")
                                                       else id(x)) for k, x in vars(v).items()))
        return v
    parts = {}
    for name in ("matrices", "camera", "buffers", "arrays", "materials", "lights", "options"):
        parts[name] = conv(getattr(ctx, name))
    ts = ctx.textures
    parts["textures"] = (tuple(sorted((n, o.version) for n, o in ts.objects.items())),
                         ts.current.name, id(ts.current), ts.generate_mipmap, ts.min_filter,
                         ts.mag_filter, ts.alpha)
    fr = ctx.frame
    parts["frame"] = (len(fr.static), [len(t) for t in fr.pending], [len(t) for t in fr.dynamic],
                      fr.in_static)
    return parts


def no_error(ctx):
    why = ctx.errors.why
    err = ctx.rcGetError()
    assert err == RC_NO_ERROR, f"error {err:#x}: {why}"

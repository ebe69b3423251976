"""The compile line (rcsdk.jitnotice): shown for a real compile of a described function,
once per burst of compiles, never for a function already compiled or not described."""
import io

import numpy as np
from numba import njit, typeof, types

from rcsdk import jitnotice


class Lines:
    def __init__(self):
        self.calls = []

    def __call__(self, text, final):
        self.calls.append((text, final))

    @property
    def finals(self):
        return [t for t, f in self.calls if f]


def _fresh():
    """A new function each call (so each compiles), described as the test's own."""
    @njit
    def f(x, y):
        s = 0.0
        for i in range(x.shape[0]):
            s += np.sin(x[i]) * y
        return s
    return f


def test_a_compile_shows_one_line_then_none():
    jitnotice.describe(__name__, lambda d, a: f"the test's {d.py_func.__name__}")
    lines = Lines()
    f = _fresh()
    with jitnotice.CompileNotice(lines, merge_s=0.0, tick_s=0.01) as notice:
        f(np.zeros(3), 1.0)
        notice.wait()
        assert len(lines.finals) == 1
        text = lines.finals[0]
        assert text.startswith("compiling the test's f (first run only, cached in ")
        assert text.endswith(" s")
        f(np.zeros(3), 2.0)          # compiled already: no line
        notice.wait()
    assert len(lines.finals) == 1
    assert notice.lines == lines.finals


def test_compiles_in_a_burst_share_the_line():
    jitnotice.describe(__name__, lambda d, a: "the test's kernels")
    lines = Lines()
    f, g = _fresh(), _fresh()
    with jitnotice.CompileNotice(lines, merge_s=0.5, tick_s=0.01) as notice:
        f(np.zeros(3), 1.0)
        g(np.zeros(3), 1.0)
        h = _fresh()
        h(np.zeros(3, dtype=np.float32), 1.0)
        notice.wait()
    assert len(lines.finals) <= 1          # one line, or none when all three took < 0.5 s
    assert all(t.startswith("compiling the test's kernels (") for t, _ in lines.calls)


def test_undescribed_compiles_show_nothing():
    lines = Lines()

    @njit
    def other(x):
        return x * 2

    other.py_func.__module__ = "someone_elses_module"
    with jitnotice.CompileNotice(lines, merge_s=0.0, tick_s=0.01) as notice:
        other(3)
        notice.wait()
    assert lines.calls == []


def test_counter_counts_described_compiles_only():
    jitnotice.describe(__name__, lambda d, a: "x")
    f = _fresh()
    with jitnotice.CompileCounter() as c:
        f(np.zeros(2), 1.0)
        f(np.zeros(2), 1.0)
    assert c.compiles == 1


def test_terminal_writer_redraws_on_a_tty_and_prints_twice_elsewhere():
    class Tty(io.StringIO):
        def isatty(self):
            return True

    tty, plain = Tty(), io.StringIO()
    for stream in (tty, plain):
        show = jitnotice.terminal_writer(stream)
        show("compiling a 1 s", False)
        show("compiling a 2 s", False)
        show("compiling a 3 s", True)
    assert tty.getvalue() == "\rcompiling a 1 s\rcompiling a 2 s\rcompiling a 3 s\n"
    assert plain.getvalue() == "compiling a 1 s\ncompiling a 3 s\n"


def test_device_kernels_are_named_by_variant_and_texture_unit():
    """The describer reads the variant off render_tiles' argument types (float type, fx, tex)."""
    from rcdevice_sim import pipeline
    from rcdevice_sim.warmup import describe_kernels

    params = list(pipeline.render_tiles.py_func.__code__.co_varnames[
        :pipeline.render_tiles.py_func.__code__.co_argcount])

    def args(dtype, fx, tex):
        t = {p: typeof(np.zeros(2, dtype=dtype)) for p in params}
        t["ip"] = typeof(np.zeros(2, dtype=np.int64))
        t["fx"], t["tex"] = fx, tex
        return tuple(t[p] for p in params)

    d = pipeline.render_tiles
    assert describe_kernels(d, args(np.float32, types.none, types.none)) == \
        "the device kernels for f24 and f32"
    assert describe_kernels(d, args(np.float64, types.none, types.int64)) == \
        "the device kernels for f64 with the texture unit"
    assert describe_kernels(d, args(np.float64, types.int64, types.none)) == \
        "the device kernels for f24x"
    from rcdevice_sim.scene import scan_tree
    assert describe_kernels(scan_tree, (typeof(np.zeros(2, dtype=np.uint32)),)) == "the device kernels"

"""A cache miss while a warmup compiles into the folder waits for the warmup's entry
(rcsdk.jitwait): the lock's life, the poll's three ends, and two processes sharing one
compile through numba's real cache."""
import os
import pathlib
import selectors
import subprocess
import sys
import textwrap
import threading
import time

from rcsdk import jitwait

ROOT = pathlib.Path(__file__).resolve().parents[2]
HOLDER = """
import sys, time
from rcsdk import jitwait
with jitwait.running(sys.argv[1]):
    print("locked", flush=True)
    sys.stdin.readline()
"""


def _holder(folder):
    """A process holding the warmup's lock on ``folder`` until its stdin closes."""
    p = subprocess.Popen([sys.executable, "-c", HOLDER, str(folder)], cwd=ROOT, text=True,
                         stdin=subprocess.PIPE, stdout=subprocess.PIPE)
    assert p.stdout.readline().strip() == "locked"
    return p


def _release(p):
    p.stdin.close()
    p.wait(30)


def test_the_lock_is_seen_while_held_and_gone_with_its_process(tmp_path):
    assert not jitwait.warmup_running(tmp_path)               # no lock file at all
    p = _holder(tmp_path)
    try:
        assert jitwait.warmup_running(tmp_path)
        assert jitwait.warmup_running(tmp_path)               # the probe took nothing
    finally:
        _release(p)
    assert not jitwait.warmup_running(tmp_path)
    p = _holder(tmp_path)
    p.kill()                                                  # a killed warmup leaves no lock
    p.wait(30)
    assert not jitwait.warmup_running(tmp_path)


def test_the_wait_ends_with_the_entry(tmp_path):
    p = _holder(tmp_path)
    calls = []

    def load():
        calls.append(1)
        return "entry" if len(calls) == 3 else None

    try:
        got = jitwait.wait_for_entry(load, tmp_path, poll_s=0.01)
    finally:
        _release(p)
    assert got == "entry" and len(calls) == 3


def test_the_wait_ends_with_the_warmup(tmp_path):
    p = _holder(tmp_path)
    calls = []

    def load():
        calls.append(1)
        if len(calls) == 5:
            _release(p)                                       # the warmup ends, no entry
        return None

    assert jitwait.wait_for_entry(load, tmp_path, poll_s=0.01) is None
    assert len(calls) == 6                                    # one last look after the end


def test_no_warmup_no_wait(tmp_path):
    calls = []
    assert jitwait.wait_for_entry(lambda: calls.append(1), tmp_path, poll_s=10.0) is None
    assert calls == [1]


def test_the_wait_gives_up_after_its_bound(tmp_path):
    p = _holder(tmp_path)
    try:
        t0 = time.perf_counter()
        got = jitwait.wait_for_entry(lambda: None, tmp_path, wait_s=0.2, poll_s=0.02)
        took = time.perf_counter() - t0
    finally:
        _release(p)
    assert got is None and 0.2 <= took < 5.0


COMPILER = """
import os, sys
from rcsdk import jitcache, jitwait
jitcache.configure()
with jitwait.running(os.environ["NUMBA_CACHE_DIR"]):
    print("locked", flush=True)
    sys.stdin.readline()                 # the waiter has missed by now
    jitwait.disable()                    # a warmup's child: it compiles
    sys.path.insert(0, sys.argv[1])
    import kern
    kern.f(3)
    print("saved", flush=True)
"""
WAITER = """
import sys
from numba.core import event
from rcsdk import jitcache, jitnotice, jitwait
jitwait.install(jitcache.configure(), tuple(sys.argv[2:]))   # the packages a warmup compiles
sys.path.insert(0, sys.argv[1])
import kern

class Count(event.Listener):
    n = 0
    def on_start(self, ev): Count.n += 1
    def on_end(self, ev): pass

event.register("numba:compile", Count())
jitnotice.describe("kern", lambda d, a: "the test's " + d.py_func.__name__)
with jitnotice.CompileNotice(lambda text, final: print(text, final, file=sys.stderr), merge_s=0.5):
    print(kern.f(3), Count.n, sum(kern.f.stats.cache_hits.values()), flush=True)
"""


def _kernel_module(folder):
    (folder / "kern.py").write_text(textwrap.dedent("""
        from numba import njit

        @njit(cache=True)
        def f(n):
            return n * (n + 1) // 2
        """))
    return {**os.environ, "NUMBA_CACHE_DIR": str(folder / "cache")}


def test_a_miss_loads_the_warmups_entry_instead_of_compiling(tmp_path):
    """Two processes through numba's own cache: the waiter misses while the 'warmup' holds the
    lock, the warmup compiles and saves, the waiter loads that entry and compiles nothing."""
    env = _kernel_module(tmp_path)
    compiler = subprocess.Popen([sys.executable, "-c", COMPILER, str(tmp_path)], cwd=ROOT,
                                env=env, text=True, stdin=subprocess.PIPE, stdout=subprocess.PIPE)
    try:
        assert compiler.stdout.readline().strip() == "locked"
        waiter = subprocess.Popen([sys.executable, "-c", WAITER, str(tmp_path), "kern"], cwd=ROOT,
                                  env=env, text=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        first = _line_within(waiter.stderr, 60.0)              # the waiter misses and waits
        assert first.startswith("waiting for the warmup in progress to compile the test's f "), first
        assert waiter.poll() is None
        compiler.stdin.write("go\n")
        compiler.stdin.flush()
        assert compiler.stdout.readline().strip() == "saved"
        out, err = waiter.communicate(timeout=60)
    finally:
        compiler.kill()
        compiler.wait(30)
    assert out.split() == ["6", "0", "1"], err               # f(3), no compile, one cache hit
    last = err.strip().splitlines()[-1]                      # the compile line's final text
    assert last.startswith("waiting for the warmup in progress to compile the test's f (first run only") \
        and last.endswith(" True"), err


def test_a_function_no_warmup_compiles_does_not_wait(tmp_path):
    """Outside the packages a warmup compiles (the link codec, a user's code) a miss compiles
    at once, warmup or not."""
    env = _kernel_module(tmp_path)
    p = _holder(tmp_path / "cache")
    try:
        out = subprocess.run([sys.executable, "-c", WAITER, str(tmp_path), "rcdevice_sim"], cwd=ROOT,
                             env=env, text=True, capture_output=True, timeout=120)
        assert jitwait.warmup_running(tmp_path / "cache")    # it ended with the lock still held
    finally:
        _release(p)
    assert out.stdout.split() == ["6", "1", "0"], out.stderr  # f(3), compiled, no cache hit
    assert "waiting" not in out.stderr


def _line_within(stream, timeout: float) -> str:
    """The next line of a subprocess's pipe, or a failure after ``timeout`` seconds."""
    with selectors.DefaultSelector() as sel:
        sel.register(stream, selectors.EVENT_READ)
        assert sel.select(timeout), f"no line within {timeout} s"
    return stream.readline()


def test_background_takes_the_lock_before_it_returns(tmp_path, monkeypatch):
    """``warmup --background`` starts its process with the lock already held and passed on."""
    from rcdevice_sim import warmup

    seen = {}

    class Popen:
        def __init__(self, args, **kw):
            seen.update(args=args, fds=kw["pass_fds"], held=jitwait.warmup_running(tmp_path),
                        session=kw["start_new_session"])
            self.pid = 1

    monkeypatch.setattr(warmup.subprocess, "Popen", Popen)
    assert warmup._background(["--precision", "f64"], str(tmp_path), 2) == 0
    assert seen["held"] and seen["session"] and len(seen["fds"]) == 1
    assert seen["args"][1:] == ["-m", "rcdevice_sim", "warmup", "--precision", "f64"]
    assert not jitwait.warmup_running(tmp_path)      # this process's copy closed on return
    assert (tmp_path / warmup.LOG_NAME).exists()


def test_wait_for_warmup_returns_when_the_lock_goes(tmp_path):
    assert jitwait.wait_for_warmup(tmp_path) < 1.0                # none running
    p = _holder(tmp_path)
    threading.Timer(0.5, _release, (p,)).start()
    waited = jitwait.wait_for_warmup(tmp_path, poll_s=0.02)
    assert waited >= 0.4 and not jitwait.warmup_running(tmp_path)
    p = _holder(tmp_path)
    try:
        assert 0.2 <= jitwait.wait_for_warmup(tmp_path, wait_s=0.2, poll_s=0.02) < 5.0  # its bound
        assert jitwait.warmup_running(tmp_path)
    finally:
        _release(p)

"""python -m rcdevice_sim warmup: which kernel sets it compiles, how its children save."""
import pathlib
import subprocess
import sys
import threading
import time

import pytest

from rcdevice_sim.warmup import _schedule, after, jobs, kernel_sets, mark

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_kernel_sets():
    """f24 and f32 share the float32 kernels; each set with and without the texture unit."""
    assert kernel_sets(["f24"]) == [("f24", False), ("f24", True)]
    assert kernel_sets(["f24", "f32"]) == kernel_sets(["f24"])
    assert kernel_sets(["f32", "f64", "f24x", "f24"]) == [
        ("f32", False), ("f32", True), ("f64", False), ("f64", True), ("f24x", False), ("f24x", True)]
    with pytest.raises(ValueError, match="expected one of f24, f64, f24x, f32"):
        kernel_sets(["f16"])


def test_jobs_include_the_kd_tree_builder():
    """The rcsdk.warmup entry point group brings the kd-tree builder's warmup."""
    assert jobs(["f24"]) == ["device:f24,notex", "device:f24,tex", "kdtree"]
    assert jobs(["f24"], device_only=True) == ["device:f24,notex", "device:f24,tex"]


def test_warmup_children_lock_their_cache_saves(tmp_path):
    """Two processes saving entries of one function cannot interleave (rcdevice_sim.warmup)."""
    code = f"""
import fcntl, threading, time
from numba.core import caching
from rcdevice_sim.warmup import locked_saves
calls = []
caching.IndexDataCacheFile.save = lambda self, key, data: calls.append(key)
locked_saves({str(tmp_path)!r})
with open({str(tmp_path / '.save-lock')!r}, "a") as f:
    fcntl.flock(f, fcntl.LOCK_EX)
    t = threading.Thread(target=caching.IndexDataCacheFile.save, args=(None, "k", None))
    t.start(); time.sleep(0.3)
    assert calls == [], calls          # waits for the lock another process holds
    fcntl.flock(f, fcntl.LOCK_UN)
t.join(5)
assert calls == ["k"], calls
print("ok")
"""
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                         timeout=120)
    assert out.stdout.strip() == "ok", out.stderr


ALL = ["device:f24x,notex", "device:f24x,tex", "device:f24,notex", "device:f24,tex",
       "device:f64,notex", "device:f64,tex", "kdtree"]


def test_a_texture_set_waits_for_its_plain_set():
    """Only a set with the texture unit waits, and only for the same variant's plain set."""
    assert after("device:f24,tex", ALL) == "device:f24,notex"
    assert after("device:f24x,tex", ALL) == "device:f24x,notex"
    assert after("device:f24,notex", ALL) is None and after("kdtree", ALL) is None
    assert after("device:f64,tex", ["device:f64,tex", "kdtree"]) is None   # plain set warm


@pytest.mark.parametrize("fail", [None, "device:f24,notex"])
def test_schedule_order_and_bound(fail):
    """Every spec runs once, at most 2 at a time, a texture set only after its plain set has
    ended (also when that failed); plain sets others wait for go before the kd-tree builder."""
    lock = threading.Lock()
    events, running, peak = [], set(), [0]

    def one(spec):
        with lock:
            events.append(("start", spec))
            running.add(spec)
            peak[0] = max(peak[0], len(running))
        time.sleep(0.02)
        with lock:
            running.discard(spec)
            events.append(("end", spec))
        return 1 if spec == fail else 0

    codes = _schedule(ALL, 2, one)
    assert codes == [int(s == fail) for s in ALL]
    starts = [s for kind, s in events if kind == "start"]
    assert sorted(starts) == sorted(ALL) and peak[0] == 2
    for spec in ALL:
        dep = after(spec, ALL)
        if dep:
            assert events.index(("end", dep)) < events.index(("start", spec)), spec
    assert starts.index("kdtree") > max(starts.index(s) for s in ALL if s.endswith("notex"))


def test_a_mark_is_per_checkout(tmp_path):
    """Two checkouts of the same sources share the cache folder but not numba's entries (kept
    by source path): one checkout's mark must not make the other skip its compile."""
    a, b = tmp_path / "a", tmp_path / "b"
    assert mark(str(tmp_path), "kdtree", a) != mark(str(tmp_path), "kdtree", b)
    assert mark(str(tmp_path), "kdtree", a) == mark(str(tmp_path), "kdtree", a)
    assert mark(str(tmp_path), "kdtree", a).parent == tmp_path

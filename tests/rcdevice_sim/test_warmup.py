"""python -m rcdevice_sim warmup: which kernel sets it compiles, how its children save."""
import pathlib
import subprocess
import sys

import pytest

from rcdevice_sim.warmup import jobs, kernel_sets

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

"""A start as a user meets it: the compile line on a cold compile, none on a warm one, and
warmup's marks.

A temporary ``XDG_CACHE_HOME`` (the SDK's own choice of folder, no ``NUMBA_CACHE_DIR``)
holds a copy of this checkout's shared cache folder without the entries of the kd-tree
builder's ``assemble.splice`` (its last step, about a second of compile) and of ``render_tiles`` (the
device's parallel frame loop, a small function over the cached tile kernel), so the cold
part is a real compile of both kinds at a fraction of the cost of compiling everything
(when the shared folder is empty, everything compiles here, only slower; the whole
kd-tree builder left out cost 15-30 s of CPU, the longest test of the suite). A user's
script (two RCFramework examples, textured and not) shows the compile line naming the
kd-tree builder and the device kernels; the same script again compiles nothing and shows no
line; ``warmup --device-only`` then finds every device set in the cache and leaves its
marks, and a second warmup starts no process.
"""
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

from rcdevice_sim.warmup import mark
from rcsdk.jitcache import cache_dir, source_key

ROOT = pathlib.Path(__file__).resolve().parents[1]
LEFT_OUT = ("assemble.splice-*", "pipeline.render_tiles-*")
"""The cache entries not copied (numba names an entry after its module and function), so
that one kd-tree function and one device function compile cold."""
pytestmark = pytest.mark.slow
TIMEOUT_S = 1800

SCRIPT = """
from rcsdk.jitnotice import CompileCounter
from examples import example_class
with CompileCounter() as c:
    for name in ("guide_2_5_frustum_fov", "guide_c_earth"):
        run = example_class(name)(width=32, height=24).run(frames=1, out_dir=None)
        assert run.frames and run.frames[0].image.shape == (24, 32, 3), name
print("compiles", c.compiles)
"""


def _run(args, env):
    return subprocess.run(args, cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=TIMEOUT_S)


def _partial_copy(shared: pathlib.Path, folder: pathlib.Path) -> None:
    folder.mkdir(parents=True)
    if not shared.is_dir():
        return
    for sub in shared.iterdir():
        if sub.is_dir():
            shutil.copytree(sub, folder / sub.name, ignore=shutil.ignore_patterns(*LEFT_OUT))


def test_cold_compiles_show_the_line_warm_runs_do_not(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    shared = cache_dir(env)
    env["XDG_CACHE_HOME"] = str(tmp_path)
    folder = tmp_path / "rcsdk" / "numba" / source_key()
    _partial_copy(shared, folder)

    first = _run([sys.executable, "-c", SCRIPT], env)
    assert first.returncode == 0, first.stderr
    assert "compiling the kd-tree builder" in first.stderr, first.stderr
    assert "the device kernels for f24 and f32" in first.stderr, first.stderr
    assert f"(first run only, cached in {folder})" in first.stderr
    assert int(first.stdout.split()[-1]) > 0

    again = _run([sys.executable, "-c", SCRIPT], env)
    assert again.returncode == 0, again.stderr
    assert "compiling" not in again.stderr, again.stderr
    assert again.stdout.split()[-1] == "0"

    warm = _run([sys.executable, "-m", "rcdevice_sim", "warmup", "--device-only"], env)
    assert warm.returncode == 0, warm.stderr
    assert "the device kernels for f24 and f32: found in the cache" in warm.stderr, warm.stderr
    assert "the device kernels for f24 and f32 with the texture unit: found in the cache" in warm.stderr
    assert sorted(p.name for p in folder.glob(".warm-*")) == sorted(
        mark(str(folder), spec).name for spec in ("device:f24,notex", "device:f24,tex"))
    again = _run([sys.executable, "-m", "rcdevice_sim", "warmup", "--device-only"], env)
    assert again.returncode == 0, again.stderr
    assert again.stderr.strip() == f"warmup: the 2 kernel sets are in the cache {folder}"

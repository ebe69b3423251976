"""A cold start as a user meets it: warmup, the compile line, and a script after them.

One empty cache folder (a temporary ``XDG_CACHE_HOME``: the SDK's own choice of folder, no
``NUMBA_CACHE_DIR``): ``python -m rcdevice_sim warmup --device-only`` compiles the f24
device kernels (with and without the texture unit) and names them on its line; then a
user's script (an RCFramework example, textured and not) compiles only the kd-tree builder,
saying so on the compile line, and renders; the same script once more compiles nothing and
shows no line. Slow: a cold compile of the f24 kernels and the kd-tree builder.
"""
import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.slow
TIMEOUT_S = 1800

SCRIPT = """
import sys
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


def test_warmup_then_a_script_compiles_only_what_warmup_left(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    from rcsdk.jitcache import source_key
    folder = tmp_path / "rcsdk" / "numba" / source_key()

    warm = _run([sys.executable, "-m", "rcdevice_sim", "warmup", "--device-only"], env)
    assert warm.returncode == 0, warm.stderr
    assert f"compiling the device kernels for f24 and f32" in warm.stderr
    assert f"(first run only, cached in {folder})" in warm.stderr
    assert "the device kernels for f24 and f32: compiled in" in warm.stderr
    assert "the device kernels for f24 and f32 with the texture unit: compiled in" in warm.stderr

    first = _run([sys.executable, "-c", SCRIPT], env)
    assert first.returncode == 0, first.stderr
    assert f"compiling the kd-tree builder (first run only, cached in {folder})" in first.stderr
    assert "compiling the device kernels" not in first.stderr, first.stderr
    assert int(first.stdout.split()[-1]) > 0

    again = _run([sys.executable, "-c", SCRIPT], env)
    assert again.returncode == 0, again.stderr
    assert "compiling" not in again.stderr, again.stderr
    assert again.stdout.split()[-1] == "0"

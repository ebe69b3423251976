"""The SDK's numba cache folder (rcsdk.jitcache): keyed by every jitted source, shared by every
process, overridden by NUMBA_CACHE_DIR, in force before the first kernel is decorated."""
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

from rcsdk import jitcache

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture
def tree(tmp_path):
    """A copy of the jitted packages' sources (only the .py files count)."""
    for folder in jitcache.JIT_SOURCES:
        shutil.copytree(ROOT / folder, tmp_path / folder, ignore=shutil.ignore_patterns("__pycache__"))
    return tmp_path


def test_key_is_the_sources(tree):
    assert jitcache.source_key(tree) == jitcache.source_key(ROOT)
    (tree / "rcdevice_sim" / "notes.txt").write_text("not a source")
    (tree / "rcdevice_sim" / "__pycache__").mkdir()
    (tree / "rcdevice_sim" / "__pycache__" / "x.cpython-311.pyc").write_bytes(b"\0")
    assert jitcache.source_key(tree) == jitcache.source_key(ROOT)


@pytest.mark.parametrize("folder", jitcache.JIT_SOURCES)
def test_a_changed_byte_anywhere_is_a_new_folder(tree, folder):
    """A callee's file (not the jitted function's own), or a constant the kernels compile in,
    changed by one byte: a new key, so a kernel is never loaded stale."""
    before = jitcache.source_key(tree)
    victim = [p for p in sorted((tree / folder).rglob("*.py"))
              if not any(p.is_relative_to(tree / skip) for skip in jitcache.NOT_COMPILED)][-1]
    data = bytearray(victim.read_bytes())
    data[len(data) // 2] ^= 0x01
    victim.write_bytes(bytes(data))
    after = jitcache.source_key(tree)
    assert after != before
    env = {"HOME": str(tree)}
    assert jitcache.cache_dir(env, tree).name == after


def test_a_new_module_in_a_subpackage_is_a_new_folder(tree):
    before = jitcache.source_key(tree)
    sub = tree / "rcddk" / "kdtree" / "split"
    sub.mkdir()
    (sub / "__init__.py").write_text("")
    assert jitcache.source_key(tree) != before


@pytest.mark.parametrize("name", ["serve/server.py", "warmup.py"])
def test_the_device_server_and_warmup_key_nothing(tree, name):
    """serve/ and warmup.py are imported by no kernel: editing them must not recompile every
    kernel; a file beside them still does."""
    before = jitcache.source_key(tree)
    edited = tree / "rcdevice_sim" / name
    edited.write_text(edited.read_text() + "\n# a comment\n")
    assert jitcache.source_key(tree) == before
    device = tree / "rcdevice_sim" / "device.py"
    device.write_text(device.read_text() + "\n# a comment\n")
    assert jitcache.source_key(tree) != before


def test_where_the_folder_is(tmp_path):
    key = jitcache.source_key(ROOT)
    assert jitcache.cache_dir({"HOME": str(tmp_path)}) == tmp_path / ".cache" / "rcsdk" / "numba" / key
    assert jitcache.cache_dir({"XDG_CACHE_HOME": str(tmp_path / "x")}) == \
        tmp_path / "x" / "rcsdk" / "numba" / key
    assert jitcache.cache_dir({"XDG_CACHE_HOME": str(tmp_path), "NUMBA_CACHE_DIR": "/elsewhere"}) == \
        pathlib.Path("/elsewhere")
    with pytest.raises(FileNotFoundError, match="no package folder"):
        jitcache.source_key(tmp_path)


def test_kernels_are_cached_in_the_chosen_folder():
    """The packages configure the cache before their decorations: the dispatchers' cache
    paths lie in the chosen folder."""
    from numba.core import config
    from rcddk.kdtree import bounds
    from rcdevice_sim import pipeline

    chosen = str(jitcache.configure())
    assert config.CACHE_DIR == chosen
    for fn in (pipeline.render_tiles, bounds.bounds_kernel):
        assert fn._cache._cache_path.startswith(chosen), (fn, fn._cache._cache_path, chosen)


def test_every_process_chooses_the_same_folder(tmp_path):
    """A user's script, the device server and make all land in one folder (no NUMBA_CACHE_DIR)."""
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    code = "import rcdevice_sim, rcddk, numba; print(numba.config.CACHE_DIR)"
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, text=True,
                         capture_output=True, timeout=120, check=True).stdout.strip()
    assert out == str(tmp_path / "rcsdk" / "numba" / jitcache.source_key(ROOT))
    assert pathlib.Path(out).is_dir()
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "mine")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, text=True,
                         capture_output=True, timeout=120, check=True).stdout.strip()
    assert out == str(tmp_path / "mine")


def test_old_key_folders_are_removed(tmp_path):
    base = tmp_path / "rcsdk" / "numba"
    current, recent, old = base / "aaaa", base / "bbbb", base / "cccc"
    for d in (current, recent, old):
        (d / "sub").mkdir(parents=True)
    month = 86400 * (jitcache.STALE_DAYS + 1)
    os.utime(current, (0, 0))
    os.utime(old, (os.stat(old).st_mtime - month,) * 2)
    assert jitcache.prune(current) == [old]
    assert current.is_dir() and recent.is_dir() and not old.exists()
    assert os.stat(current).st_mtime > month      # marked as used now


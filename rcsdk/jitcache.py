"""The one numba cache folder of the SDK's compiled kernels, keyed by their sources.

numba's cache notices a change to the file of a jitted function but not to the files of the
functions it calls (a callee inlined from another module keeps the stale code), so the SDK
keys its cache folder by a hash of every ``.py`` file of the folders that hold jitted code
(less the device server, which no kernel imports) and of ``rchal.spec``, whose constants
the kernels freeze in as they compile (``JIT_SOURCES``, all their files whatever their
layout): a changed byte in any of them is
a new folder, and stale code never runs. ``make``, the tests, the benches and a user's scripts
all compute the same folder, so they share the compiled kernels.

Where: ``$XDG_CACHE_HOME/rcsdk/numba/<key>`` (default ``~/.cache/rcsdk/numba/<key>``). A
user folder rather than one beside the installed package: a package installed by root or
from a read-only image cannot write beside itself, and a user folder is the same for every
checkout and venv of one user (numba keeps each source file's entries apart inside it).
When it cannot be created, a folder under the temporary directory is used instead.
``NUMBA_CACHE_DIR`` in the environment overrides the choice (a bench that wants a cold
start sets an empty temporary one).

Every change of the sources leaves the folder of the old key behind (a few MB per variant):
``configure`` marks its folder as used (its time stamp) and removes the sibling key folders
unused for ``STALE_DAYS``; a folder given by ``NUMBA_CACHE_DIR`` is never touched.

``configure()`` must run before the first ``@njit(cache=True)`` decoration of the SDK
(numba reads ``config.CACHE_DIR`` when a dispatcher enables its cache): ``rcddk`` and
``rcdevice_sim`` call it first thing in their ``__init__``.
"""
from __future__ import annotations

import hashlib
import os
import pathlib
import shutil
import tempfile
import time
from collections.abc import Mapping

JIT_SOURCES = ("rcdevice_sim", "rcddk/kdtree", "rchal/spec")
"""The folders whose sources key the cache: every jitted function lives in the first two
(the device model, the kd-tree builder, which imports nothing else of rcddk), and the
register and record constants they compile in come from ``rchal.spec``."""
NOT_COMPILED = ("rcdevice_sim/serve", "rcdevice_sim/warmup.py")
"""Folders and files inside JIT_SOURCES that no kernel imports (the device server, the
warmup command): a change there compiles nothing again."""
ENV_OVERRIDE = "NUMBA_CACHE_DIR"
ROOT = pathlib.Path(__file__).resolve().parents[1]
"""The folder that holds the SDK's packages (installed side by side)."""
KEY_CHARS = 16
STALE_DAYS = 30

_configured: pathlib.Path | None = None


def source_key(root: pathlib.Path = ROOT, folders: tuple[str, ...] = JIT_SOURCES) -> str:
    """A hash of every ``.py`` file of ``folders`` under ``root`` (names and bytes)."""
    h = hashlib.sha256()
    for folder in folders:
        base = root / folder
        if not base.is_dir():
            raise FileNotFoundError(f"jit cache key: no package folder {base}")
        for path in sorted(base.rglob("*.py")):
            if any(path.is_relative_to(root / skip) for skip in NOT_COMPILED):
                continue
            h.update(path.relative_to(root).as_posix().encode())
            h.update(b"\0")
            h.update(path.read_bytes())
            h.update(b"\0")
    return h.hexdigest()[:KEY_CHARS]


def default_base(env: Mapping[str, str] = os.environ) -> pathlib.Path:
    """The user cache folder of the SDK's kernels: ``$XDG_CACHE_HOME/rcsdk/numba``."""
    xdg = env.get("XDG_CACHE_HOME") or os.path.join(env.get("HOME") or os.path.expanduser("~"),
                                                    ".cache")
    return pathlib.Path(xdg) / "rcsdk" / "numba"


def cache_dir(env: Mapping[str, str] = os.environ, root: pathlib.Path = ROOT) -> pathlib.Path:
    """The folder numba caches the SDK's kernels in: ``NUMBA_CACHE_DIR`` when the environment
    sets it, else the user cache folder keyed by ``source_key(root)``."""
    override = env.get(ENV_OVERRIDE)
    if override:
        return pathlib.Path(override)
    return default_base(env) / source_key(root)


def _writable(path: pathlib.Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(path, os.W_OK)


def prune(folder: pathlib.Path, days: float = STALE_DAYS) -> list[pathlib.Path]:
    """Mark ``folder`` as used now and remove its sibling key folders unused for ``days``;
    returns the removed ones."""
    os.utime(folder)
    cutoff = time.time() - days * 86400
    removed = []
    for other in folder.parent.iterdir():
        if other != folder and other.is_dir() and other.stat().st_mtime < cutoff:
            shutil.rmtree(other, ignore_errors=True)
            removed.append(other)
    return removed


def configure() -> pathlib.Path:
    """Point numba's cache at ``cache_dir()`` (once per process) and return the folder.

    Sets ``numba.config.CACHE_DIR`` and not the environment, so that a subprocess (a device
    server, a test's copy of the sources) computes its own key from its own sources.
    """
    global _configured
    if _configured is not None:
        return _configured
    from numba.core import config

    path = cache_dir()
    if not os.environ.get(ENV_OVERRIDE):
        if not _writable(path):
            path = pathlib.Path(tempfile.gettempdir()) / f"rcsdk-numba-{os.getuid()}" / path.name
            path.mkdir(parents=True, exist_ok=True)
        prune(path)
    config.CACHE_DIR = str(path)
    _configured = path
    return path

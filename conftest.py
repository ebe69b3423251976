"""Suite-wide pytest setup: markers by folder, and the ``soak`` switch.

The numba cache folder needs nothing here: ``rcddk`` and ``rcdevice_sim`` choose it
themselves (rcsdk/jitcache.py), for this process and for every subprocess a test starts.

Markers (declared in pyproject.toml, ``--strict-markers``): ``oracle`` for every test under
``tests/oracle/`` (Mesa's GL ES 1.1), given here by folder so that a new oracle test file
cannot miss it; ``slow`` and ``e2e`` are set in the test files themselves. ``make check``
runs ``-m "not slow and not oracle and not e2e"``.

The SDK's environment switches (``RC_DEVICE``, ``RC_PRECISION``, ``RC_COMPAT``,
``RC_CAPTURE``, ``RC_ERROR_CHECKING``) are cleared for the session: the tests assert the
defaults and set a switch where they test it, so a user's shell that sets one for their own
programs does not fail the suite.

``soak`` (a fixture): True under ``RCSDK_SOAK=1`` (``make soak``): tests marked ``soak`` run
their long version (more fuzz frames, more seeds) then.

Under pytest-xdist (``make test`` and ``make check`` run ``-n <2 x cores> --dist loadfile
--no-loadscope-reorder``: each file on one worker, so a module's servers, cluster or captured
stream start once), the files with a test that ``make check`` leaves out (``slow``, ``e2e``,
``oracle``: the cold compile of tests/test_startup.py, the server processes) are handed out
first, in collection order, so that the workers finish together instead of one running a
40-second test at the end while the other waits. A run without workers keeps pytest's order.

While a warmup compiles into the SDK's cache folder (``make test`` starts it in the
background beside the suite, rcsdk/jitwait.py), a test that needs a kernel waits for the
warmup's entry, so the order follows what the files need (``WHILE_WARMING``): first the
folders whose tests need no device kernel (the register map and links, the cache), then
those that need the first kernels the warmup saves (f24 and the kd-tree builder: the
driver, the API), then the slow, e2e and oracle files, then the rest (the device units and
the extremes, every variant). A test marked ``e2e`` (servers, links, the Dask pool: their
timeouts must not count a compile in another process) first waits for the warmup to end;
much of an e2e file's time is spent waiting on a link or a timeout, which the CPU-bound
files after it fill. A wrong guess costs time only: a test waits for what it needs. The
controller looks once and tells every worker (``workerinput``), so that all sort alike.
"""
from __future__ import annotations

import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parent
BY_FOLDER = {ROOT / "tests" / "oracle": "oracle"}
SOAK_ENV = "RCSDK_SOAK"
SDK_ENV = ("RC_DEVICE", "RC_PRECISION", "RC_COMPAT", "RC_CAPTURE", "RC_ERROR_CHECKING")
LONG_MARKERS = ("slow", "e2e", "oracle")
"""The markers of the tests ``make check`` leaves out: their files go first to the workers."""
WARMUP_KEY = "rcsdk_warmup_running"
WHILE_WARMING = (("tests/rchal", "tests/rcsdk", "tests/streams"), ("tests/rcddk", "tests/rcapi"))
"""The order of the folders while a warmup runs: these groups first, then the slow, e2e and
oracle files, then every other file (tests/ itself, the device units, the extremes), each
group in collection order."""


def _warming_rank(path: pathlib.Path, long_files: set) -> int:
    rel = path.relative_to(ROOT).as_posix()
    for rank, folders in enumerate(WHILE_WARMING):
        if path not in long_files and any(rel.startswith(f + "/") for f in folders):
            return rank
    return len(WHILE_WARMING) + (path not in long_files)


def _cache_folder() -> pathlib.Path:
    from rcsdk import jitcache

    return jitcache.configure()


@pytest.hookimpl(optionalhook=True)
def pytest_configure_node(node) -> None:
    """xdist's controller, per worker: whether a warmup is compiling as the session starts."""
    from rcsdk import jitwait

    node.workerinput[WARMUP_KEY] = jitwait.warmup_running(_cache_folder())


def pytest_configure(config) -> None:
    for name in SDK_ENV:
        os.environ.pop(name, None)


def pytest_collection_modifyitems(config, items) -> None:
    for item in items:
        path = pathlib.Path(str(item.fspath)).resolve()
        for folder, marker in BY_FOLDER.items():
            if folder in path.parents:
                item.add_marker(marker)
    if hasattr(config, "workerinput"):  # an xdist worker: every worker sorts alike
        long_files = {item.path for item in items if any(item.get_closest_marker(m) for m in LONG_MARKERS)}
        if config.workerinput.get(WARMUP_KEY):
            items.sort(key=lambda item: _warming_rank(item.path, long_files))
        else:
            items.sort(key=lambda item: item.path not in long_files)  # stable: a file's order kept


def pytest_runtest_setup(item) -> None:
    if item.get_closest_marker("e2e"):
        from rcsdk import jitwait

        jitwait.wait_for_warmup(_cache_folder())


@pytest.fixture(scope="session")
def soak() -> bool:
    """Whether the long versions run (``RCSDK_SOAK=1``, ``make soak``)."""
    return os.environ.get(SOAK_ENV, "") not in ("", "0")

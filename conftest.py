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
        items.sort(key=lambda item: item.path not in long_files)  # stable: a file's order kept


@pytest.fixture(scope="session")
def soak() -> bool:
    """Whether the long versions run (``RCSDK_SOAK=1``, ``make soak``)."""
    return os.environ.get(SOAK_ENV, "") not in ("", "0")

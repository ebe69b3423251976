"""Command-stream capture at the HAL: the file format, the recorder and the reader.

``docs/streams.md`` documents the file. Importing this package is cheap; the modules that
compress (``format``, ``recorder``, ``reader``) need the optional ``zstandard`` package
(``pip install rcsdk[streams]``) and say so when it is missing.
"""
from __future__ import annotations

import os
from pathlib import Path

from ..transport import Transport

CAPTURE_ENV = "RC_CAPTURE"
_opened: dict[str, int] = {}


def capture_path(path: str | os.PathLike | None) -> Path | None:
    """The file to capture into: ``path``, else ``RC_CAPTURE``, else None (no capture).

    Taken from the environment, the second and later HALs of one process write
    ``NAME.1.rcs``, ``NAME.2.rcs`` ... beside ``NAME.rcs`` so that none overwrites another.
    """
    if path:
        return Path(path)
    env = os.environ.get(CAPTURE_ENV)
    if not env:
        return None
    n = _opened.get(env, 0)
    _opened[env] = n + 1
    p = Path(env)
    return p if n == 0 else p.with_name(f"{p.stem}.{n}{p.suffix}")


def wrap(transport: Transport, path: str | os.PathLike | None) -> Transport:
    """``transport`` itself, or a recorder around it when a capture file is asked for."""
    target = capture_path(path)
    if target is None:
        return transport
    from .recorder import CaptureTransport
    return CaptureTransport(transport, target)

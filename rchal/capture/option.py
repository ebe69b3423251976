"""The ``?capture=PATH`` option of every device URL: the recorder as a registered wrapper.

Listed in the ``rcsdk.wrappers`` entry point group (``rchal.registry``); it imports the
recorder (and zstandard) only when a URL carries the option.
"""
from __future__ import annotations

from pathlib import Path

from ..options import Option
from ..registry import Wrapper
from ..transport import Transport


def _wrap(transport: Transport, path: str, url: str) -> Transport:
    from .recorder import CaptureTransport
    return CaptureTransport(transport, path)


def _member(path: str, k: int) -> str:
    """The file of the k-th board of a pool URL: ``NAME.k.rcs`` beside ``NAME.rcs`` (as
    ``RC_CAPTURE`` names the HALs after the first), so that no board overwrites another."""
    p = Path(path)
    return str(p.with_name(f"{p.stem}.{k}{p.suffix}"))


WRAPPER = Wrapper(Option("capture", str, "record every transaction into the command-stream file PATH "
                         "(docs/streams.md; the boards of a pool URL after the first into PATH's "
                         "NAME.1.rcs, NAME.2.rcs ...)", "PATH"), _wrap, _member)

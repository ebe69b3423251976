"""The ``?capture=PATH`` option of every device URL: the recorder as a registered wrapper.

Listed in the ``rcsdk.wrappers`` entry point group (``rchal.registry``); it imports the
recorder (and zstandard) only when a URL carries the option.
"""
from __future__ import annotations

from ..options import Option
from ..registry import Wrapper
from ..transport import Transport


def _wrap(transport: Transport, path: str, url: str) -> Transport:
    from .recorder import CaptureTransport
    return CaptureTransport(transport, path)


WRAPPER = Wrapper(Option("capture", str, "record every transaction into the command-stream file PATH "
                         "(docs/streams.md)", "PATH"), _wrap)

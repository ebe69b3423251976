"""The ``rcsdk.devices`` entry point: builds a device from URL options (all strings)."""
from __future__ import annotations

from .device import Device


def create_device(precision: str = "f24", memory_mib: str | int = 256) -> Device:
    """A device for ``inproc://?precision=...&memory_mib=...``."""
    try:
        mib = int(memory_mib)
    except ValueError:
        raise ValueError(f"memory_mib={memory_mib!r}: expected a whole number of MiB") from None
    if not 1 <= mib <= 4096:
        raise ValueError(f"memory_mib={mib}: expected 1..4096")
    return Device(memory_bytes=mib << 20, precision=precision)

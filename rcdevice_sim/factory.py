"""The ``rcsdk.devices`` entry point: builds a device from URL options (all strings)."""
from __future__ import annotations

from .device import Device


def _whole(name: str, value: str | int | None) -> int | None:
    if value is None:
        return None
    try:
        return int(value)
    except ValueError:
        raise ValueError(f"{name}={value!r}: expected a whole number") from None


def create_device(precision: str = "f24", memory_mib: str | int = 256, clock_mhz: str | int | None = None,
                  threads: str | int | None = None) -> Device:
    """A device for ``inproc://?precision=...&memory_mib=...&clock_mhz=...&threads=...``
    (clock and threads: boardclock.py; without them the model's defaults)."""
    mib = _whole("memory_mib", memory_mib)
    assert mib is not None
    if not 1 <= mib <= 4096:
        raise ValueError(f"memory_mib={mib}: expected 1..4096")
    return Device(memory_bytes=mib << 20, precision=precision, clock_mhz=_whole("clock_mhz", clock_mhz),
                  threads=_whole("threads", threads))

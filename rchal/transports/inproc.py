"""``inproc://``: the device model in this process, reached by direct calls.

The URL takes no path; its options (``precision``, ``memory_mib``, ``clock_mhz``,
``threads``) go to the device factory.

rchal may not import the device model (layers import downward only), so the model is found
through the ``rcsdk.devices`` entry point group, as Mesa finds a driver by name: the
``rcdevice_sim`` package registers its factory there in pyproject.toml. Memory writes hand the
caller's array to the device, which copies it once into device memory; reads return a view.
"""
from __future__ import annotations

import functools
from importlib.metadata import entry_points
from typing import Any, Mapping

import numpy as np

from ..options import Option, UrlError
from ..registry import PRECISION, Scheme
from ..spec.registers import DEFAULT_CLOCK_MHZ, MAX_CLOCK_MHZ
from ..transport import DeviceModel, ProgressCallback, Transport, TransportError

ENTRY_POINT_GROUP = "rcsdk.devices"


@functools.cache
def load_device_factory(name: str = "inproc"):
    """The factory registered under ``name`` in the ``rcsdk.devices`` entry point group (read
    once per process, as rchal.registry's schemes are: a scan of the installed packages'
    entry points took 10 ms, paid by every inproc:// device opened)."""
    found = [ep for ep in entry_points(group=ENTRY_POINT_GROUP) if ep.name == name]
    if not found:
        raise TransportError(f"no device model registered as {name!r} in entry point group "
                             f"{ENTRY_POINT_GROUP!r}; is the rcsdk package installed (pip install -e .)?")
    return found[0].load()


class InprocTransport(Transport):
    """Direct calls into a device object in this process."""

    def __init__(self, device: DeviceModel | None = None, **options) -> None:
        self.device = device if device is not None else load_device_factory()(**options)
        self.url = "inproc://"

    def read_regs(self, addr: int, count: int) -> np.ndarray:
        return self.device.reg_read(addr, count)

    def write_regs(self, addr: int, words: np.ndarray) -> None:
        self.device.reg_write(addr, np.asarray(words, dtype=np.uint32))

    def read_mem(self, addr: int, nbytes: int, progress: ProgressCallback | None = None) -> np.ndarray:
        out = self.device.mem_read(addr, nbytes)
        if progress:
            progress(nbytes, nbytes)
        return out

    def write_mem(self, addr: int, data: np.ndarray, progress: ProgressCallback | None = None) -> None:
        self.device.mem_write(addr, data)
        if progress:
            progress(len(data), len(data))

    def mem_size(self) -> int:
        return self.device.mem_size()


MEMORY_MIB = Option("memory_mib", int, "MiB of device memory (the device model's default and limits apply)",
                    "N", exclusive_minimum=0)
CLOCK_MHZ = Option("clock_mhz", int, f"the board clock the model stands for (SIMX.clock_mhz, default "
                   f"{DEFAULT_CLOCK_MHZ}); given, the model paces its frames to that clock and reports "
                   f"their measured time as tick_count (several boards: docs/cluster.md)", "MHZ",
                   minimum=1, maximum=MAX_CLOCK_MHZ)
THREADS = Option("threads", int, "numba threads of this device's kernels (default: numba's); given, "
                 "tick_count is the measured frame time, as with clock_mhz", "N", minimum=1)
DEVICE_OPTIONS = (PRECISION, MEMORY_MIB, CLOCK_MHZ, THREADS)
"""The URL options that go to the device factory as its keyword arguments."""


def open_inproc(url: str, rest: str, options: Mapping[str, Any]) -> InprocTransport:
    """A new device model from the ``rcsdk.devices`` factory, built with the URL's precision,
    memory size, clock and threads (the factory's keyword arguments)."""
    if rest:
        raise UrlError("inproc:// takes no path")
    return InprocTransport(**{o.name: options[o.name] for o in DEVICE_OPTIONS if o.name in options})


SCHEME = Scheme("inproc", "inproc://", "the device model in this process (the default), no copies",
                open_inproc, options=(MEMORY_MIB, CLOCK_MHZ, THREADS))

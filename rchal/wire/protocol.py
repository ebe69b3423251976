"""The protocol's numbers, the payload layouts of INFO and WAIT_IRQ, and the calls a device
answers (``DeviceModel``), shared by both ends.

The frame layout is in ``codec``; the reasons for these values are in docs/link-protocol.md.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from .codec import MIN_PAYLOAD, OVERHEAD

DEVICE_MAX_PAYLOAD = 16384
"""Payload a device announces by default."""
HOST_MAX_PAYLOAD = 16384
"""Payload a host accepts by default; the link uses the smaller of the two."""
WIRE_BUDGET = 0.05
"""Seconds one frame may take on the wire; caps the payload on slow serial links."""

REPLY_TIMEOUT = 0.3
"""Seconds the host waits for the first answer (or keepalive) to one transmission."""
RETRIES = 4
"""Retransmissions after a timeout or a damaged answer, before LinkTimeout."""
KEEPALIVE_INTERVAL = 0.1
"""Seconds between BUSY frames the device sends while a request is in progress."""
PING_INTERVAL = 2.0
"""Seconds a host may stay silent before it sends PING, so a device server can drop a host
that has been silent for longer than its keepalive bound (``serve --idle-timeout``)."""
BUSY_RETRY_DELAY = 0.05
"""Seconds the host waits before resending a request the device NACKed as BUSY."""

INFO_FORMAT = struct.Struct("<IIQI")
"""INFO answer: protocol version, max payload, memory bytes, keepalive ms; then a UTF-8 name,
optionally followed by a NUL and ``key=value`` extensions separated by ``;``."""
INFO_EXTENSION_SEPARATOR = b"\0"
"""Ends the name where the INFO answer carries extensions (``clock_mhz=N``): a compatible
addition to version 1. A host that predates it shows them as the tail of the device's name;
a device that predates it sends none, and the host takes the clock as unknown."""
WAIT_REQUEST = struct.Struct("<III")
"""WAIT_IRQ request payload: mask, value, device-side timeout in ms."""
WAIT_ANSWER = struct.Struct("<II")
"""WAIT_IRQ answer payload (ACK or NACK WAIT_TIMEOUT): last register word, ms waited."""


class DeviceModel(Protocol):
    """What a device exposes to a transport: the calls the link protocol carries."""

    def reg_read(self, addr: int, count: int) -> np.ndarray: ...
    def reg_write(self, addr: int, words: np.ndarray) -> None: ...
    def mem_read(self, addr: int, nbytes: int) -> np.ndarray: ...
    def mem_write(self, addr: int, data: np.ndarray) -> None: ...
    def mem_size(self) -> int: ...


@dataclass(frozen=True)
class LinkInfo:
    """What a device announces in its INFO answer."""

    version: int
    max_payload: int
    mem_size: int
    keepalive_interval: float
    name: str
    clock_mhz: int | None = None
    """The board clock the device announces (HARDWARE.md 9.4's GetClockMHz), None if it does not."""

    def pack(self) -> bytes:
        ext = f"clock_mhz={int(self.clock_mhz)}" if self.clock_mhz is not None else ""
        return INFO_FORMAT.pack(self.version, self.max_payload, self.mem_size,
                                round(self.keepalive_interval * 1000)) + self.name.encode() \
            + (INFO_EXTENSION_SEPARATOR + ext.encode() if ext else b"")

    @classmethod
    def unpack(cls, payload: bytes) -> "LinkInfo":
        if len(payload) < INFO_FORMAT.size:
            raise ValueError(f"INFO answer of {len(payload)} bytes: expected at least {INFO_FORMAT.size}")
        version, max_payload, mem_size, keepalive_ms = INFO_FORMAT.unpack_from(payload)
        name, _, ext = payload[INFO_FORMAT.size:].partition(INFO_EXTENSION_SEPARATOR)
        fields = dict(item.partition("=")[::2] for item in ext.decode("utf-8", errors="replace").split(";")
                      if item)
        clock = fields.get("clock_mhz", "")
        return cls(version, max_payload, mem_size, keepalive_ms / 1000, name.decode("utf-8", errors="replace"),
                   int(clock) if clock.isdigit() and int(clock) > 0 else None)


def negotiated_payload(host_max: int, device_max: int, byte_time: float) -> int:
    """The payload both ends accept, capped so one frame crosses in WIRE_BUDGET seconds,
    in whole register words and never below MIN_PAYLOAD."""
    limit = min(host_max, device_max)
    if byte_time > 0:
        limit = min(limit, int(WIRE_BUDGET / byte_time) - OVERHEAD)
    return max(MIN_PAYLOAD, limit // 64 * 64)


"""What the link decoder costs on hostile input, against random bytes in the same run.

Each input is ``--mib`` MiB fed in 64 KB pieces (a socket read) to a ``Decoder`` with the
device's default maximum payload: random bytes (the reference), valid 16 KB frames, and the
adversarial streams of docs/link-protocol.md section 7: false magics ("RLRL...",
"RL\\x01\\x00..."), authentic headers announcing huge lengths, near-frames (an authentic
header whose frame CRC fails, every 28 bytes) and forged headers nested in each other's
payloads. Printed: MB/s, the slowdown against random bytes, and the decoder's work counters
per KiB fed (Python steps, header candidates checked in bulk, payload-CRC bytes).

    .venv/bin/python -m bench.link_decoder [--mib 4]
"""
from __future__ import annotations

import argparse
import os
import struct
import time
import zlib

from rchal.wire.codec import HEADER, MAGIC, Decoder, Frame, Kind, Op, encode, prepare
from rchal.wire.protocol import DEVICE_MAX_PAYLOAD

PIECE = 65536


def authentic(length: int, seq: int = 3) -> bytes:
    fields = HEADER.pack(MAGIC, 1, Kind.REQUEST, Op.MEM_WRITE, 0, seq, 0, 0, length)
    return fields + struct.pack("<I", zlib.crc32(fields))


def streams(size: int) -> dict[str, bytes]:
    frame = encode(Frame(Kind.REQUEST, Op.MEM_WRITE, 1, payload=os.urandom(16000)))
    nested = b"".join(authentic(16000 - 24 * i, seq=i) for i in range(660))

    def fill(unit: bytes) -> bytes:
        return (unit * (size // len(unit) + 1))[:size]
    return {"random bytes": os.urandom(size), "valid 16 KB frames": fill(frame), "RLRL...": fill(MAGIC),
            "RL 01 00 ...": fill(b"RL\x01\x00"), "huge lengths": fill(authentic(1 << 30)),
            "near-frames": fill(authentic(0) + b"XXXX"), "nested forged headers": fill(nested)}


def measure(data: bytes) -> tuple[float, dict[str, int]]:
    decoder = Decoder(DEVICE_MAX_PAYLOAD)
    t0 = time.perf_counter()
    for start in range(0, len(data), PIECE):
        decoder.feed(data[start:start + PIECE])
    decoder.drop_stale()
    return time.perf_counter() - t0, decoder.work


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--mib", type=float, default=4.0, help="MiB per input (default 4)")
    args = p.parse_args()
    prepare()
    size = int(args.mib * (1 << 20))
    rows = [(name, *measure(data)) for name, data in streams(size).items()]
    reference = rows[0][1]
    print(f"| input ({args.mib:g} MiB) | MB/s | slowdown vs random | steps/KiB | candidates/KiB | CRC bytes/KiB |")
    print("|---|---|---|---|---|---|")
    for name, seconds, work in rows:
        kib = size / 1024
        print(f"| {name} | {size / seconds / 1e6:.1f} | {seconds / reference:.1f}x | {work['steps'] / kib:.2f} | "
              f"{work['candidates'] / kib:.1f} | {work['crc_bytes'] / kib:.0f} |")


if __name__ == "__main__":
    main()

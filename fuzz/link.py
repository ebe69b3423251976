"""Fuzz target: the link ``Decoder`` (rchal.wire.codec), the first code a peer's bytes reach.

The first byte picks the decoder's maximum payload and how the rest is cut into the pieces a
stream delivers; the rest is the stream. Checked on every input: only frames and rejections
come out, every rejection covers at least one byte, every byte is accounted for, the buffer
stays below one maximum frame, and the decoding work stays within its documented bounds.
"""
from __future__ import annotations

from rchal.wire.codec import MIN_PAYLOAD, Decoder, Frame, Rejection, work_bound

PAYLOADS = (MIN_PAYLOAD, 1024, 16384, 65536)


def check(data: bytes) -> None:
    if not data:
        return
    control, stream = data[0], data[1:]
    decoder = Decoder(PAYLOADS[control & 3])
    piece = 1 + (control >> 2) * 97  # 1 .. 6112 bytes per read
    items: list = []
    for start in range(0, len(stream), piece):
        items += decoder.feed(stream[start:start + piece])
        assert decoder.buffered < decoder.max_frame, decoder.buffered
    items += decoder.drop_stale()
    assert decoder.buffered == 0
    assert all(isinstance(i, Frame) or (isinstance(i, Rejection) and i.byte_count > 0) for i in items)
    fed = sum(i.wire_size if isinstance(i, Frame) else i.byte_count for i in items)
    assert fed == len(stream), (fed, len(stream))
    for name, limit in work_bound(len(stream), decoder.work["parses"]).items():
        assert decoder.work[name] <= limit, (name, decoder.work[name], limit)
    assert all(len(i.payload) <= decoder.max_payload for i in items if isinstance(i, Frame))

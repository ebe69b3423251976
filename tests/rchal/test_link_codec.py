"""The link frame codec: round trips, detection of every single-bit error, and a decoder that
turns any byte string into frames or reasoned rejections with bounded memory."""
from __future__ import annotations

import struct
import zlib

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rchal.wire.codec import (HEADER, HEADER_SIZE, MAGIC, MIN_PAYLOAD, OVERHEAD, Decoder, Frame,
                                   Kind, Op, Reject, Rejection, encode, prepare, work_bound)
from rchal.wire.codec import CRC_CREDIT

@pytest.fixture(autouse=True, scope="module")
def compiled_scan() -> None:
    """The bulk scan compiled before hypothesis times the first example."""
    prepare()


frames = st.builds(
    Frame,
    kind=st.integers(0, 255), op=st.integers(0, 255), seq=st.integers(0, 0xFFFF),
    addr=st.integers(0, 2 ** 32 - 1), arg=st.integers(0, 2 ** 32 - 1),
    payload=st.binary(max_size=1500), reason=st.integers(0, 255), version=st.integers(0, 255))


def feed_in_pieces(decoder: Decoder, data: bytes, cuts: list[int]) -> list:
    """Feed ``data`` split at the given positions (as a stream delivers it)."""
    out, start = [], 0
    for cut in sorted(c % (len(data) + 1) for c in cuts) + [len(data)]:
        out += decoder.feed(data[start:cut] if cut >= start else b"")
        start = max(start, cut)
    return out


def accounted(items: list, decoder: Decoder) -> int:
    """Bytes the decoder answered for: frames, rejections, and what it still holds."""
    return sum(i.wire_size if isinstance(i, Frame) else i.byte_count for i in items) + decoder.buffered


@given(frames, st.lists(st.integers(0, 4000), max_size=6))
def test_round_trip_in_any_pieces(frame: Frame, cuts: list[int]) -> None:
    decoder = Decoder()
    assert feed_in_pieces(decoder, encode(frame), cuts) == [frame]
    assert decoder.buffered == 0


@given(st.lists(frames, min_size=1, max_size=5), st.lists(st.integers(0, 10000), max_size=8))
def test_back_to_back_frames(many: list[Frame], cuts: list[int]) -> None:
    assert feed_in_pieces(Decoder(), b"".join(map(encode, many)), cuts) == many


@given(frames, st.data())
def test_every_single_bit_error_is_detected_and_the_next_frame_survives(frame: Frame, data) -> None:
    wire = bytearray(encode(frame))
    bit = data.draw(st.integers(0, 8 * len(wire) - 1), label="bit")
    wire[bit // 8] ^= 1 << (bit % 8)
    follower = Frame(Kind.ACK, Op.INFO, 7, payload=b"after")
    decoder = Decoder()
    items = decoder.feed(bytes(wire)) + decoder.feed(encode(follower))
    assert [i for i in items if isinstance(i, Frame)] == [follower]
    assert all(isinstance(i, Rejection) for i in items[:-1])
    assert accounted(items, decoder) == len(wire) + follower.wire_size


@settings(max_examples=300)
@given(st.lists(st.binary(max_size=3000) | st.sampled_from([MAGIC, MAGIC[:1], b"RLRL", b"\x01RL\x00"]),
                max_size=20), st.sampled_from([MIN_PAYLOAD, 1024, 65536]))
def test_any_bytes_give_frames_or_rejections_with_bounded_memory(pieces: list[bytes], max_payload: int) -> None:
    decoder = Decoder(max_payload)
    items, fed = [], 0
    for piece in pieces:
        items += decoder.feed(piece)
        fed += len(piece)
        assert decoder.buffered < decoder.max_frame
    assert all(isinstance(i, (Frame, Rejection)) for i in items)
    assert all(i.byte_count > 0 for i in items if isinstance(i, Rejection))
    assert accounted(items, decoder) == fed


@given(st.binary(max_size=600), frames, st.binary(max_size=600))
def test_garbage_around_a_frame_is_rejected_as_such(before: bytes, frame: Frame, after: bytes) -> None:
    decoder = Decoder()
    items = decoder.feed(before + encode(frame) + after)
    assert [i for i in items if isinstance(i, Frame)] == [frame]


def test_a_megabyte_of_noise_in_odd_pieces_stays_bounded() -> None:
    import random
    rng = random.Random(1)
    noise = bytes(rng.getrandbits(8) for _ in range(1 << 20)).replace(b"Q", MAGIC)
    decoder = Decoder(MIN_PAYLOAD)
    items, pos = [], 0
    while pos < len(noise):
        n = rng.randint(1, 70000)
        items += decoder.feed(noise[pos:pos + n])
        pos += n
        assert decoder.buffered < decoder.max_frame
    assert not any(isinstance(i, Frame) for i in items)
    assert accounted(items, decoder) == len(noise)


def forged_header(length: int, seq: int = 3) -> bytes:
    """A header with a valid header CRC announcing ``length`` payload bytes."""
    fields = HEADER.pack(MAGIC, 1, Kind.REQUEST, Op.MEM_WRITE, 0, seq, 0x100, 0, length)
    return fields + struct.pack("<I", zlib.crc32(fields))


def test_an_oversized_frame_is_rejected_by_its_authentic_header() -> None:
    items = Decoder(MIN_PAYLOAD).feed(forged_header(MIN_PAYLOAD + 1))
    assert items == [Rejection(Reject.TOO_LARGE, HEADER_SIZE, Frame(Kind.REQUEST, Op.MEM_WRITE, 3, 0x100))]


def test_a_damaged_payload_names_the_request_it_belonged_to() -> None:
    wire = bytearray(encode(Frame(Kind.REQUEST, Op.MEM_WRITE, 9, 0x40, payload=b"x" * 40)))
    wire[HEADER_SIZE + 5] ^= 0x10
    items = Decoder().feed(bytes(wire))
    assert items[0].reason is Reject.BAD_CRC and items[0].byte_count == 1
    assert items[0].header == Frame(Kind.REQUEST, Op.MEM_WRITE, 9, 0x40)
    assert accounted(items, Decoder()) == len(wire)


def test_a_frame_cut_short_does_not_swallow_the_next_one() -> None:
    """A sender that stopped mid-frame and started again: after the silence that follows the
    restart's first frame, the receiver drops the stale partial frame and finds it."""
    cut = encode(Frame(Kind.REQUEST, Op.MEM_WRITE, 1, payload=b"a" * 200))[:100]
    whole = Frame(Kind.REQUEST, Op.INFO, 2)
    decoder = Decoder()
    assert decoder.feed(cut + encode(whole)) == []
    items = decoder.drop_stale()
    assert [i for i in items if isinstance(i, Frame)] == [whole]
    assert items[0] == Rejection(Reject.STALE, 1, Frame(Kind.REQUEST, Op.MEM_WRITE, 1))
    assert decoder.buffered == 0 and accounted(items, decoder) == len(cut) + whole.wire_size


@given(st.binary(max_size=3000), st.lists(frames, max_size=3))
def test_dropping_a_stale_buffer_empties_it_and_accounts_for_every_byte(noise: bytes, many: list[Frame]) -> None:
    decoder = Decoder()
    wire = b"".join(map(encode, many))
    items = decoder.feed(wire + noise) + decoder.drop_stale()
    assert decoder.buffered == 0
    assert [i for i in items if isinstance(i, Frame)][:len(many)] == many
    assert accounted(items, decoder) == len(wire) + len(noise)


@pytest.mark.parametrize("field, value", [("seq", 0x10000), ("addr", -1), ("arg", 2 ** 32), ("kind", 256)])
def test_encode_names_a_field_that_does_not_fit(field: str, value: int) -> None:
    fields = dict(kind=0, op=1, seq=0, addr=0, arg=0)
    fields[field] = value
    with pytest.raises(ValueError, match=field):
        encode(Frame(**fields))


def test_encode_refuses_a_payload_over_the_protocol_limit() -> None:
    with pytest.raises(ValueError, match="65536"):
        encode(Frame(0, 1, 0, payload=bytes(65537)))


def test_overhead_is_as_documented() -> None:
    assert (HEADER_SIZE, OVERHEAD) == (24, 28)


# the cost per byte is bounded on every input ------------------------------------------------
def authentic(length: int, kind: int = Kind.REQUEST, seq: int = 3) -> bytes:
    """A header whose CRC holds announcing ``length`` payload bytes (the payload CRC is not)."""
    fields = HEADER.pack(MAGIC, 1, kind, Op.MEM_WRITE, 0, seq, 0, 0, length)
    return fields + struct.pack("<I", zlib.crc32(fields))


adversarial_units = st.one_of(
    st.just(MAGIC), st.just(b"RL\x01\x00"), st.just(MAGIC[:1]),          # false magics
    st.builds(authentic, st.integers(0, 2 ** 32 - 1)),                  # huge (or any) lengths
    st.builds(lambda n, pad: authentic(n) + bytes(pad), st.integers(0, 64), st.integers(0, 80)),
    frames.map(lambda f: encode(f)[:-1]),                               # near-frames: one byte short
    frames.map(encode),
    st.binary(max_size=64))


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(adversarial_units, st.integers(1, 400)), min_size=1, max_size=12),
       st.sampled_from([MIN_PAYLOAD, 16384, 65536]), st.integers(1, 70000))
def test_decoding_work_stays_within_its_bound_on_adversarial_input(units, max_payload, piece) -> None:
    """Operation counts, not timings: steps, header candidates and CRC bytes per byte fed."""
    stream = b"".join(unit * repeat for unit, repeat in units)
    decoder = Decoder(max_payload)
    items = feed_in_pieces(decoder, stream, list(range(piece, len(stream), piece)))
    items += decoder.drop_stale()
    assert accounted(items, decoder) == len(stream)
    bound = work_bound(len(stream), decoder.work["parses"])
    assert all(decoder.work[k] <= bound[k] for k in bound), (decoder.work, bound)


@pytest.mark.parametrize("unit", [MAGIC, b"RL\x01\x00", b"RL" + bytes(22)], ids=["RLRL", "RL0100", "RL_zeros"])
def test_a_stream_of_false_magics_is_skipped_in_bulk(unit: bytes) -> None:
    """A megabyte of false magics costs a few Python steps per piece, not one per magic."""
    decoder = Decoder()
    stream = unit * ((1 << 20) // len(unit))
    items = feed_in_pieces(decoder, stream, list(range(65536, len(stream), 65536)))
    assert not any(isinstance(i, Frame) for i in items)
    assert decoder.work["steps"] <= 3 * decoder.work["parses"]
    assert decoder.work["candidates"] >= 0.99 * len(stream) // len(unit)  # the bulk scan saw them


def test_nested_forged_frames_cost_bounded_crc_work() -> None:
    """Authentic headers every 24 bytes, each announcing the rest of a 16 KB frame: without
    the credit every byte would be hashed hundreds of times."""
    stream = b"".join(authentic(16000 - 24 * i, seq=i) for i in range(600))
    decoder = Decoder(16384)
    items = feed_in_pieces(decoder, stream, []) + decoder.drop_stale()
    assert accounted(items, decoder) == len(stream)
    assert decoder.work["crc_bytes"] <= (CRC_CREDIT + 1) * len(stream)

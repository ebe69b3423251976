"""Link sessions: LinkClient (rchal.link) and LinkServer (rcdevice_sim.serve) over in-memory
pipes, a fault-injecting relay and a TCP socket, with a small fake device that logs every write
it applies."""
from __future__ import annotations

import random
import socket
import threading
import time
from contextlib import contextmanager

import numpy as np
import pytest

from rcdevice_sim.serve.server import EndReason, LinkServer
from rcdevice_sim.serve.streams import SocketStream, pty_stream
from rchal.link.host import LinkClient
from rchal.link.streams import open_serial_stream
from rchal.testing import FaultyRelay, pipe_pair
from rchal.transport import LinkTimeout, TransportError
from rchal.wire.bytestream import ByteStream, StreamClosed
from rchal.wire.codec import Decoder, Frame, Kind, Nack, Op, encode
from rchal.wire.protocol import negotiated_payload

REG_WORDS = 0x28000 // 4
MEM_BYTES = 1 << 20


class FakeDevice:
    """Registers and memory in numpy arrays; ``writes`` logs every write applied.

    Out-of-range accesses are recorded in ``errors`` and read as zeros, as the real device
    model does. ``slow_write`` makes every register write take that long (a frame render).
    """

    def __init__(self, slow_write: float = 0.0) -> None:
        self.regs = np.zeros(REG_WORDS, dtype=np.uint32)
        self.mem = np.zeros(MEM_BYTES, dtype=np.uint8)
        self.writes: list[tuple[str, int, bytes]] = []
        self.errors: list[str] = []
        self.slow_write = slow_write
        self.resets = 0

    def _span(self, what: str, start: int, n: int, size: int) -> bool:
        if 0 <= start and start + n <= size:
            return True
        self.errors.append(f"{what} {start:#x}+{n}")
        return False

    def reg_read(self, addr: int, count: int) -> np.ndarray:
        i = addr // 4
        return self.regs[i:i + count].copy() if self._span("reg_read", i, count, REG_WORDS) \
            else np.zeros(count, np.uint32)

    def reg_write(self, addr: int, words: np.ndarray) -> None:
        time.sleep(self.slow_write)
        self.writes.append(("reg", addr, words.tobytes()))
        if addr == 0xBAD0:
            raise RuntimeError("register 0xbad0 is cursed")
        i = addr // 4
        if self._span("reg_write", i, len(words), REG_WORDS):
            self.regs[i:i + len(words)] = words

    def mem_read(self, addr: int, nbytes: int) -> np.ndarray:
        return self.mem[addr:addr + nbytes].copy() if self._span("mem_read", addr, nbytes, MEM_BYTES) \
            else np.zeros(nbytes, np.uint8)

    def mem_write(self, addr: int, data: np.ndarray) -> None:
        self.writes.append(("mem", addr, data.tobytes()))
        if self._span("mem_write", addr, len(data), MEM_BYTES):
            self.mem[addr:addr + len(data)] = data

    def mem_size(self) -> int:
        return MEM_BYTES

    def reset(self) -> None:
        self.resets += 1
        self.regs[:] = 0


@contextmanager
def serving(device: FakeDevice, stream: ByteStream, **server_options):
    """A LinkServer on ``stream`` in a thread; yields it; stops and joins it afterwards."""
    server = LinkServer(device, stream, **server_options)
    stop = threading.Event()
    ended: list[EndReason] = []
    thread = threading.Thread(target=lambda: ended.append(server.serve_forever(stop)), daemon=True)
    thread.start()
    try:
        yield server, ended
    finally:
        stop.set()
        thread.join(5)
        assert not thread.is_alive(), "server did not stop"


@contextmanager
def session(device: FakeDevice | None = None, server_options=None, **client_options):
    """(client, device, server) over an in-memory pipe."""
    device = device or FakeDevice()
    host_end, device_end = pipe_pair()
    with serving(device, device_end, **(server_options or {})) as (server, _):
        client = LinkClient(host_end, **client_options)
        try:
            yield client, device, server
        finally:
            client.close()


@contextmanager
def relayed(device: FakeDevice, relay_options: dict, **client_options):
    """(client, device, server, relay): the host talks to the server through a FaultyRelay."""
    host_end, relay_host = pipe_pair()
    relay_dev, device_end = pipe_pair()
    relay = FaultyRelay(relay_host, relay_dev, **relay_options).start()
    try:
        with serving(device, device_end) as (server, _):
            client = LinkClient(host_end, **client_options)
            yield client, device, server, relay
    finally:
        relay.close()


class LoseAnswers(ByteStream):
    """Host-side stream wrapper that throws away the next ``n`` non-empty reads when armed."""

    def __init__(self, inner: ByteStream) -> None:
        self.inner, self.to_lose = inner, 0

    def write(self, data: bytes) -> None:
        self.inner.write(data)

    def read(self, max_bytes: int, timeout: float) -> bytes:
        data = self.inner.read(max_bytes, timeout)
        if data and self.to_lose:
            self.to_lose -= 1
            return b""
        return data

    def close(self) -> None:
        self.inner.close()


def test_registers_and_memory_round_trip() -> None:
    with session() as (client, device, _):
        assert client.mem_size() == MEM_BYTES and client.info.name == "rcdevice"
        client.write_regs(0x80, np.arange(16, dtype=np.uint32) + 0xA0)
        assert list(client.read_regs(0x80, 16)) == list(range(0xA0, 0xB0))
        assert client.read_regs(0x80, 1).dtype == np.uint32
        blob = np.frombuffer(bytes(range(256)) * 5, dtype=np.uint8)
        client.write_mem(1000, blob)
        assert np.array_equal(client.read_mem(1000, blob.size), blob)
        assert device.writes[0] == ("reg", 0x80, (np.arange(16, dtype="<u4") + 0xA0).tobytes())


def test_a_bad_address_is_the_device_s_to_record_not_an_error_on_the_link() -> None:
    with session() as (client, device, _):
        assert not client.read_regs(0x100000, 4).any()
        assert device.errors == ["reg_read 0x40000+4"]


def test_large_memory_transfers_are_chunked_to_the_negotiated_payload_with_progress() -> None:
    with session(max_payload=1024) as (client, device, server):
        assert client.payload == 1024
        data = np.random.default_rng(5).integers(0, 256, 100_000, dtype=np.uint8)
        seen: list[tuple[int, int]] = []
        client.write_mem(4096, data, progress=lambda done, total: seen.append((done, total)))
        chunks = [w for w in device.writes if w[0] == "mem"]
        assert len(chunks) == 98 and all(len(c[2]) <= 1024 for c in chunks)
        assert [c[1] for c in chunks] == list(range(4096, 4096 + 100_000, 1024))
        assert seen[-1] == (100_000, 100_000) and len(seen) == 98
        assert np.array_equal(client.read_mem(4096, data.size), data)


def test_register_bursts_beyond_one_frame_are_split_at_consecutive_addresses() -> None:
    with session(max_payload=256) as (client, device, _):
        client.write_regs(0x20000, np.arange(150, dtype=np.uint32))
        assert [(w[1], len(w[2]) // 4) for w in device.writes] == [(0x20000, 64), (0x20100, 64), (0x20200, 22)]
        assert list(client.read_regs(0x20000, 150)) == list(range(150))


def test_payload_is_capped_so_a_frame_crosses_a_slow_serial_line_in_50_ms() -> None:
    assert negotiated_payload(16384, 16384, 10 / 115200) == 512
    assert negotiated_payload(16384, 4096, 10 / 3_000_000) == 4096
    assert negotiated_payload(16384, 16384, 0.0) == 16384
    assert negotiated_payload(16384, 16384, 10 / 300) == 256


def test_a_retransmitted_write_is_applied_once() -> None:
    device = FakeDevice()
    host_end, device_end = pipe_pair()
    lossy = LoseAnswers(host_end)
    with serving(device, device_end) as (server, _):
        client = LinkClient(lossy, reply_timeout=0.1)
        lossy.to_lose = 2
        client.write_regs(0x84, np.array([0x12345678], dtype=np.uint32))
        assert device.writes == [("reg", 0x84, bytes.fromhex("78563412"))]
        assert client.stats["retries"] == 2 and client.stats["timeouts"] == 2
        assert server.stats["duplicates"] == 2
        assert client.read_regs(0x84, 1)[0] == 0x12345678
        client.close()


def test_a_slow_answer_is_waited_for_thanks_to_keepalives() -> None:
    """A register write that renders for 2.5 s (longer than the dead-link bound) succeeds."""
    with session(FakeDevice(slow_write=2.5)) as (client, device, server):
        t0 = time.monotonic()
        client.write_regs(0xBC, np.array([0xA], dtype=np.uint32))
        assert 2.4 < time.monotonic() - t0 < 4.0
        assert client.stats["busy"] >= 10 and client.stats["retries"] == 0
        assert len(device.writes) == 1


def test_a_render_longer_than_the_timeout_is_reported() -> None:
    with session(FakeDevice(slow_write=1.5), timeout=0.5) as (client, _, _):
        t0 = time.monotonic()
        with pytest.raises(LinkTimeout, match="still busy"):
            client.write_regs(0xBC, np.array([0xA], dtype=np.uint32))
        assert time.monotonic() - t0 < 1.2


def test_the_device_waits_for_a_register_field_with_its_own_timeout() -> None:
    with session() as (client, device, _):
        threading.Timer(0.6, lambda: device.regs.__setitem__(0xBC // 4, 0x4)).start()
        result = client.wait_reg(0xBC, 0x4, 0x4, timeout=5.0)
        assert result.reached and result.word == 0x4 and 0.5 < result.waited < 2.0
        missed = client.wait_reg(0xC0, 0xFF, 1, timeout=0.4)
        assert not missed.reached and missed.word == 0 and missed.waited >= 0.4
        assert client.stats["retries"] == 0


def test_device_errors_and_refusals_name_the_request() -> None:
    with session(FakeDevice()) as (client, device, _):
        with pytest.raises(TransportError,
                           match=r"REG_WRITE at 0xbad0.*DEVICE_ERROR: RuntimeError: register 0xbad0 is cursed"):
            client.write_regs(0xBAD0, np.array([1], dtype=np.uint32))
        client.reset()
        assert device.resets == 1
        assert client.read_regs(0, 2).tolist() == [0, 0]


def test_reset_on_a_device_without_reset_is_refused_clearly() -> None:
    class NoReset(FakeDevice):
        reset = None

    with session(NoReset()) as (client, _, _):
        with pytest.raises(TransportError, match="UNSUPPORTED"):
            client.reset()


def exchange(stream: ByteStream, frame_bytes: bytes, timeout: float = 2.0) -> list[Frame]:
    """Send raw bytes, return the frames answered until a non-BUSY one arrives."""
    stream.write(frame_bytes)
    decoder, frames = Decoder(), []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        frames += [f for f in decoder.feed(stream.read(65536, 0.05)) if isinstance(f, Frame)]
        if frames and frames[-1].kind != Kind.BUSY:
            return frames
    raise AssertionError(f"no answer to {frame_bytes[:40]!r}; got {frames}")


@pytest.mark.parametrize("request_frame, reason", [
    (Frame(Kind.REQUEST, 99, 1), Nack.BAD_OPCODE),
    (Frame(Kind.REQUEST, Op.REG_WRITE, 2, payload=b"abc"), Nack.BAD_LENGTH),
    (Frame(Kind.REQUEST, Op.REG_READ, 3, arg=5000), Nack.TOO_LARGE),
    (Frame(Kind.REQUEST, Op.MEM_READ, 4, arg=20000), Nack.TOO_LARGE),
    (Frame(Kind.REQUEST, Op.INFO, 5, version=2), Nack.BAD_VERSION),
    (Frame(Kind.REQUEST, Op.MEM_WRITE, 6, payload=bytes(17000)), Nack.TOO_LARGE),
])
def test_malformed_requests_are_nacked_with_a_reason(request_frame: Frame, reason: Nack) -> None:
    host_end, device_end = pipe_pair()
    with serving(FakeDevice(), device_end):
        answer = exchange(host_end, encode(request_frame))[-1]
        assert (answer.kind, answer.reason, answer.seq) == (Kind.NACK, reason, request_frame.seq)


def test_a_damaged_request_is_nacked_bad_crc_and_garbage_is_survived() -> None:
    host_end, device_end = pipe_pair()
    with serving(FakeDevice(), device_end) as (server, _):
        wire = bytearray(encode(Frame(Kind.REQUEST, Op.MEM_WRITE, 8, payload=b"z" * 64)))
        wire[40] ^= 1
        answer = exchange(host_end, bytes(random.Random(2).randbytes(5000)) + bytes(wire))[-1]
        assert (answer.kind, answer.reason, answer.seq) == (Kind.NACK, Nack.BAD_CRC, 8)
        info = exchange(host_end, encode(Frame(Kind.REQUEST, Op.INFO, 9)))[-1]
        assert info.kind == Kind.ACK and server.stats["garbage_bytes"] >= 5000


def test_a_host_vanishing_mid_frame_ends_the_session_cleanly_and_the_device_serves_the_next() -> None:
    device = FakeDevice()
    host_end, device_end = pipe_pair()
    with serving(device, device_end) as (_, ended):
        host_end.write(encode(Frame(Kind.REQUEST, Op.MEM_WRITE, 1, payload=bytes(5000)))[:2000])
        host_end.close()
        deadline = time.monotonic() + 2
        while not ended and time.monotonic() < deadline:
            time.sleep(0.01)
        assert ended == [EndReason.PEER_CLOSED]
    with session(device) as (client, _, _):
        client.write_regs(0, np.array([7], dtype=np.uint32))
        assert device.writes == [("reg", 0, bytes([7, 0, 0, 0]))]


def test_a_new_host_on_the_same_line_after_one_died_mid_frame() -> None:
    """Serial: no EOF. The partial frame goes stale and the next host's INFO gets through."""
    device = FakeDevice()
    host_end, device_end = pipe_pair()
    with serving(device, device_end):
        host_end.write(encode(Frame(Kind.REQUEST, Op.MEM_WRITE, 1, payload=bytes(9000)))[:3000])
        client = LinkClient(host_end)
        client.write_regs(4, np.array([9], dtype=np.uint32))
        assert device.writes == [("reg", 4, bytes([9, 0, 0, 0]))]
        assert client.stats["retries"] == 0


def test_a_pulled_cable_gives_link_timeout_within_2_s() -> None:
    with relayed(FakeDevice(), {}) as (client, _, _, relay):
        client.write_regs(0, np.array([1], dtype=np.uint32))
        relay.pull_cable()
        with pytest.raises(LinkTimeout, match="after 5 transmissions"):
            client.read_regs(0, 1)
        assert time.monotonic() - relay.pulled_at < 2.0
        assert client.stats["timeouts"] == 5


def test_a_cable_pulled_mid_transfer_gives_link_timeout_within_2_s() -> None:
    with relayed(FakeDevice(), {"pull_after_bytes": 300_000}) as (client, _, _, relay):
        with pytest.raises(LinkTimeout):
            client.write_mem(0, np.zeros(MEM_BYTES, dtype=np.uint8))
        assert relay.pulled_at is not None and time.monotonic() - relay.pulled_at < 2.0


def test_a_cable_pulled_during_a_long_render_is_noticed_within_2_s() -> None:
    with relayed(FakeDevice(slow_write=3.0), {}) as (client, _, _, relay):
        threading.Timer(0.5, relay.pull_cable).start()
        with pytest.raises(LinkTimeout):
            client.write_regs(0xBC, np.array([0xA], dtype=np.uint32))
        assert time.monotonic() - relay.pulled_at < 2.0


def test_100_mixed_exchanges_through_a_noisy_cable_leave_exactly_the_expected_state() -> None:
    device = FakeDevice()
    relay_options = dict(byte_error_rate=1e-3, seed=1234)
    with relayed(device, relay_options) as (client, _, _, relay):
        rng = np.random.default_rng(99)
        regs = np.zeros(64, dtype=np.uint32)
        mem = np.zeros(4096, dtype=np.uint8)
        writes = 0
        for _ in range(100):
            choice = rng.integers(4)
            if choice == 0:
                i, n = int(rng.integers(0, 48)), int(rng.integers(1, 17))
                words = rng.integers(0, 2 ** 32, n, dtype=np.uint32)
                client.write_regs(0x1000 + 4 * i, words)
                regs[i:i + n] = words
                writes += 1
            elif choice == 1:
                a, n = int(rng.integers(0, 4000)), int(rng.integers(1, 97))
                data = rng.integers(0, 256, n, dtype=np.uint8)
                client.write_mem(a, data)
                mem[a:a + n] = data
                writes += 1
            elif choice == 2:
                i, n = int(rng.integers(0, 48)), int(rng.integers(1, 17))
                assert np.array_equal(client.read_regs(0x1000 + 4 * i, n), regs[i:i + n])
            else:
                a, n = int(rng.integers(0, 4000)), int(rng.integers(1, 97))
                assert np.array_equal(client.read_mem(a, n), mem[a:a + n])
        assert len(device.writes) == writes, "every write applied exactly once"
        assert np.array_equal(device.regs[0x400:0x440], regs)
        assert np.array_equal(device.mem[:4096], mem)
        injected = sum(relay.injected[k] for k in ("drop", "flip", "duplicate", "delay"))
        assert injected >= 5, relay.injected
        assert client.stats["retries"] > 0, client.stats


def test_over_tcp_with_pyserial_socket_url() -> None:
    """Host: pyserial ``socket://``; device: SocketStream on the accepted connection."""
    listener = socket.create_server(("127.0.0.1", 0))
    port = listener.getsockname()[1]
    accepted: list[socket.socket] = []
    threading.Thread(target=lambda: accepted.append(listener.accept()[0]), daemon=True).start()
    host_stream = open_serial_stream(f"socket://127.0.0.1:{port}")
    deadline = time.monotonic() + 2
    while not accepted and time.monotonic() < deadline:
        time.sleep(0.01)
    device = FakeDevice()
    with serving(device, SocketStream(accepted[0])) as (_, ended):
        client = LinkClient(host_stream, url=f"socket://127.0.0.1:{port}")
        data = np.random.default_rng(3).integers(0, 256, 200_000, dtype=np.uint8)
        client.write_mem(0, data)
        assert np.array_equal(client.read_mem(0, data.size), data)
        client.close()
        deadline = time.monotonic() + 2
        while not ended and time.monotonic() < deadline:
            time.sleep(0.01)
        assert ended == [EndReason.PEER_CLOSED]
    listener.close()


def test_a_closed_pipe_reports_stream_closed_after_the_rest_is_read() -> None:
    a, b = pipe_pair()
    a.write(b"last words")
    a.close()
    assert b.read(100, 0.1) == b"last words"
    with pytest.raises(StreamClosed):
        b.read(100, 0.1)
    with pytest.raises(StreamClosed):
        b.write(b"x")


def test_over_a_pty_opened_by_the_host_as_a_serial_port() -> None:
    """Host: pyserial on the pty path at 3 Mbaud; device: pty_stream; two hosts in turn."""
    device_stream, path = pty_stream()
    device = FakeDevice()
    with serving(device, device_stream):
        for value in (1, 2):
            host_stream = open_serial_stream(path, baudrate=3_000_000)
            client = LinkClient(host_stream, url=f"serial://{path}?baud=3000000")
            assert client.payload == 14912  # 50 ms of wire at 300 kB/s
            client.write_regs(0x20, np.array([value], dtype=np.uint32))
            data = np.full(20_000, value, dtype=np.uint8)
            client.write_mem(0, data)
            assert np.array_equal(client.read_mem(0, data.size), data)
            client.close()
        assert [w[2] for w in device.writes if w[0] == "reg"] == [bytes([1, 0, 0, 0]), bytes([2, 0, 0, 0])]
    device_stream.close()

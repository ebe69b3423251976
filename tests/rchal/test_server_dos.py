"""The device server cannot be held or starved: a legitimate host completes its exchanges
while a peer floods "RL" bytes, sits silent, stops in the middle of a frame, or 200
connections arrive; a served host that falls silent is dropped and the next is served.

Everything runs on 127.0.0.1 in this process (the server's accept loop and gate in a thread,
a fake device), every loop is bounded in count and time, and every adversary stops itself.
"""
from __future__ import annotations

import gc
import os
import socket
import threading
import time
import weakref
from contextlib import contextmanager

import numpy as np
import pytest

from rchal.link.host import LinkClient
from rchal.link.streams import open_serial_stream
from rchal.transport import TransportError
from rchal.wire.codec import Decoder, Frame, Kind, Nack, Op, encode
from rcdevice_sim.serve.cli import serve_listener
from rcdevice_sim.serve.streams import listen_tcp
from .test_link_session import FakeDevice

ROOT_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
HANDSHAKE_TIMEOUT = 0.5
EXCHANGES = 40
HOST_BUDGET = 10.0
"""Seconds the legitimate host's exchanges may take under attack (they take ~0.1 s alone)."""


@contextmanager
def device_server(idle_timeout: float | None = None, token: str | None = None):
    """(host, port, device) of serve_listener on 127.0.0.1 with a fake device."""
    listener = listen_tcp("127.0.0.1", 0)
    device = FakeDevice()
    stop = threading.Event()
    thread = threading.Thread(target=serve_listener, args=(device, listener, stop, idle_timeout,
                                                           lambda conn, addr: f"{addr[0]}:{addr[1]}"),
                              kwargs={"token": token, "handshake_timeout": HANDSHAKE_TIMEOUT}, daemon=True)
    thread.start()
    try:
        yield listener.getsockname()[:2] + (device,)
    finally:
        stop.set()
        thread.join(10)
        listener.close()
        assert not thread.is_alive(), "server did not stop"


def connect(host: str, port: int, **options) -> LinkClient:
    return LinkClient(open_serial_stream(f"socket://{host}:{port}"), timeout=5, **options)


def legit_exchanges(host: str, port: int) -> float:
    """Connect, do EXCHANGES write/read round trips checking each; returns the seconds taken."""
    t0 = time.monotonic()
    client = connect(host, port)
    try:
        for i in range(EXCHANGES):
            words = np.arange(i, i + 8, dtype=np.uint32)
            client.write_regs(0x100, words)
            assert np.array_equal(client.read_regs(0x100, 8), words)
    finally:
        client.close()
    return time.monotonic() - t0


@contextmanager
def adversary(target, *args):
    """Run ``target(stop, *args)`` in a thread for the duration; it must stop when asked."""
    stop = threading.Event()
    thread = threading.Thread(target=target, args=(stop, *args), daemon=True)
    thread.start()
    try:
        time.sleep(0.1)  # the adversary is there first
        yield
    finally:
        stop.set()
        thread.join(10)
        assert not thread.is_alive()


def rl_flood(stop: threading.Event, host: str, port: int, sent: list[int]) -> None:
    """Reconnect and send "RLRL..." until stopped (at most 300 connections, 20 s)."""
    chunk = b"RL" * 32768
    deadline = time.monotonic() + 20
    for _ in range(300):
        if stop.is_set() or time.monotonic() > deadline:
            return
        try:
            with socket.create_connection((host, port), timeout=1) as s:
                while not stop.is_set() and time.monotonic() < deadline:
                    s.sendall(chunk)
                    sent[0] += len(chunk)
        except OSError:
            pass  # the gate closed us: come back


def test_a_host_is_served_while_a_peer_floods_false_magics() -> None:
    with device_server() as (host, port, _):
        sent = [0]
        with adversary(rl_flood, host, port, sent):
            taken = legit_exchanges(host, port)
        assert taken < HOST_BUDGET
        assert sent[0] > 0


def test_rl_bytes_before_the_handshake_cost_at_most_the_handshake_budget() -> None:
    """A peer that sends 2 MB of "RL" is closed after HANDSHAKE_BYTES; the next host is served."""
    with device_server() as (host, port, _):
        with socket.create_connection((host, port), timeout=2) as s:
            s.settimeout(2)
            sent = 0
            with pytest.raises(OSError):
                for _ in range(64):
                    s.sendall(b"RL" * 16384)
                    sent += 32768
                    time.sleep(0.01)
            assert sent < 2 << 20
        assert legit_exchanges(host, port) < HOST_BUDGET


def sit(stop: threading.Event, host: str, port: int, first: bytes, closed_after: list[float]) -> None:
    """Connect, send ``first``, then wait (at most 5 s) for the server to close the connection."""
    with socket.create_connection((host, port), timeout=2) as s:
        s.sendall(first)
        t0 = time.monotonic()
        s.settimeout(0.1)
        while time.monotonic() - t0 < 5:
            try:
                if s.recv(4096) == b"":
                    closed_after.append(time.monotonic() - t0)
                    return
            except socket.timeout:
                continue
            except OSError:
                closed_after.append(time.monotonic() - t0)
                return


@pytest.mark.parametrize("first", [b"", encode(Frame(Kind.REQUEST, Op.MEM_WRITE, 1, payload=bytes(9000)))[:3000]],
                         ids=["silent", "half_frame"])
def test_a_silent_or_half_frame_peer_neither_holds_the_device_nor_stays(first: bytes) -> None:
    with device_server() as (host, port, _):
        closed_after: list[float] = []
        with adversary(sit, host, port, first, closed_after):
            assert legit_exchanges(host, port) < HOST_BUDGET
            deadline = time.monotonic() + 5
            while not closed_after and time.monotonic() < deadline:
                time.sleep(0.05)
        assert closed_after and closed_after[0] < HANDSHAKE_TIMEOUT + 1.0


@pytest.mark.parametrize("connects", [200, 400])
def test_a_connection_flood_is_accepted_promptly_and_the_host_is_served(connects: int) -> None:
    """Row 9: a backlog and an accept loop that keep up (no ~1 s SYN retransmit stalls), and
    held connections beyond the gate's limit do not lock the next host out."""
    with device_server() as (host, port, _):
        latencies: list[float] = []
        held: list[socket.socket] = []
        try:
            for _ in range(connects):
                t0 = time.monotonic()
                held.append(socket.create_connection((host, port), timeout=5))
                latencies.append(time.monotonic() - t0)
            assert legit_exchanges(host, port) < HOST_BUDGET
        finally:
            for s in held:
                s.close()
        assert len(latencies) == connects
        assert max(latencies) < 0.9, sorted(latencies)[-5:]  # a SYN dropped from a full backlog waits 1 s


def handshake(host: str, port: int) -> socket.socket:
    """A raw connection that completes the handshake (INFO answered ACK) and then says nothing."""
    s = socket.create_connection((host, port), timeout=2)
    s.sendall(encode(Frame(Kind.REQUEST, Op.INFO, 1)))
    decoder, frames = Decoder(), []
    deadline = time.monotonic() + 2
    while not frames and time.monotonic() < deadline:
        frames = [f for f in decoder.feed(s.recv(4096)) if isinstance(f, Frame)]
    assert frames and frames[0].kind == Kind.ACK
    return s


def test_a_served_host_silent_past_the_idle_bound_is_dropped_and_the_next_is_served() -> None:
    with device_server(idle_timeout=0.5) as (host, port, _):
        silent = handshake(host, port)
        try:
            with pytest.raises(TransportError, match="IN_USE"):
                connect(host, port)
            t0 = time.monotonic()
            assert silent.recv(4096) == b""  # the server closed it
            assert time.monotonic() - t0 < 2.0
            assert legit_exchanges(host, port) < HOST_BUDGET
        finally:
            silent.close()


def test_an_idle_host_that_pings_keeps_its_session() -> None:
    with device_server(idle_timeout=0.5) as (host, port, _):
        client = connect(host, port, keepalive=0.1)
        try:
            client.write_regs(0x40, np.array([7], np.uint32))
            time.sleep(1.5)
            assert client.pings >= 5
            assert int(client.read_regs(0x40, 1)[0]) == 7
        finally:
            client.close()


def test_a_request_before_the_handshake_is_refused_with_a_reason() -> None:
    with device_server() as (host, port, device):
        with socket.create_connection((host, port), timeout=2) as s:
            s.sendall(encode(Frame(Kind.REQUEST, Op.REG_WRITE, 5, 0x10, payload=b"\1\0\0\0")))
            data, deadline = b"", time.monotonic() + 2
            while time.monotonic() < deadline:
                piece = s.recv(4096)
                if not piece:
                    break
                data += piece
        (answer,) = [f for f in Decoder().feed(data) if isinstance(f, Frame)]
        assert (answer.kind, answer.reason, answer.seq) == (Kind.NACK, Nack.HANDSHAKE, 5)
        assert b"INFO" in answer.payload
        assert device.writes == []



def test_a_client_dropped_without_close_is_collected_and_frees_the_device() -> None:
    """The ping thread holds its client weakly: an abandoned client does not hold the device."""
    with device_server(idle_timeout=0.5) as (host, port, _):
        client = connect(host, port, keepalive=0.1)
        client.read_regs(0, 1)
        ref = weakref.ref(client)
        del client
        gc.collect()
        assert ref() is None
        deadline = time.monotonic() + 3
        while True:
            try:
                assert legit_exchanges(host, port) < HOST_BUDGET
                break
            except TransportError:
                assert time.monotonic() < deadline, "the abandoned session still holds the device"
                time.sleep(0.1)

"""The token: a server that has one serves only a host that proves it, without the token ever
crossing the link; a wrong or missing token is refused with a reason and logged; a server
without one stays as before; the URL carries it and `serve --allow-remote` requires one."""
from __future__ import annotations

import hmac
import logging
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from rchal.transport import TransportError
from rchal.url import open_transport
from rchal.wire.auth import NONCE_SIZE, device_proof, host_proof
from rchal.wire.codec import Decoder, Frame, Kind, Nack, Op, encode
from .test_server_dos import ROOT_DIR, connect, device_server

TOKEN = "s3cret-token-of-32-characters-xy"


class Tap:
    """Records every byte a host sends, by wrapping its socket's sendall/send."""

    def __init__(self, monkeypatch) -> None:
        self.sent = bytearray()
        for name in ("send", "sendall"):
            original = getattr(socket.socket, name)

            def spy(sock, data, *args, _original=original):
                self.sent += bytes(data)
                return _original(sock, data, *args)
            monkeypatch.setattr(socket.socket, name, spy)


def test_the_right_token_is_accepted_and_never_sent(monkeypatch) -> None:
    tap = Tap(monkeypatch)
    with device_server(token=TOKEN) as (host, port, device):
        client = open_transport(f"socket://{host}:{port}?token={TOKEN}&timeout=5")
        try:
            client.write_regs(0x20, np.array([42], np.uint32))
            assert int(client.read_regs(0x20, 1)[0]) == 42
        finally:
            client.close()
    assert len(tap.sent) > 0 and TOKEN.encode() not in tap.sent


@pytest.mark.parametrize("token, reason, message", [
    ("wrong-token-of-32-characters-xyz", "AUTH_FAILED", "wrong token"),
    (None, "AUTH_REQUIRED", r"this device server requires a token.*\?token="),
])
def test_a_wrong_or_missing_token_is_refused_with_a_reason_and_logged(token, reason, message, caplog) -> None:
    with caplog.at_level(logging.WARNING, logger="rcdevice_sim.serve"):
        with device_server(token=TOKEN) as (host, port, device):
            query = f"?token={token}" if token else ""
            t0 = time.monotonic()
            with pytest.raises(TransportError, match=f"NACK {reason}: {message}"):
                open_transport(f"socket://{host}:{port}{query}")
            assert time.monotonic() - t0 < 2.0
            assert device.writes == []
    assert any("refused host 127.0.0.1" in r.getMessage() and ("wrong token" if token else "no token")
               in r.getMessage() for r in caplog.records), [r.getMessage() for r in caplog.records]


def test_a_token_sent_to_a_server_without_one_is_refused_clearly() -> None:
    with device_server() as (host, port, _):
        with pytest.raises(TransportError, match="takes no token"):
            open_transport(f"socket://{host}:{port}?token={TOKEN}")
        connect(host, port).close()  # loopback without a token: as before


def test_the_token_is_hidden_in_error_messages() -> None:
    with device_server(token=TOKEN) as (host, port, _):
        with pytest.raises(TransportError) as info:
            open_transport(f"socket://{host}:{port}?token=not-the-token-but-long-enough")
    assert "not-the-token" not in str(info.value) and "token=***" in str(info.value)


def test_a_recorded_proof_does_not_open_a_new_connection() -> None:
    """The device's nonce is new per connection, so replaying a captured proof fails."""
    with device_server(token=TOKEN) as (host, port, _):
        def step(s, decoder, seq, arg, payload) -> Frame:
            s.sendall(encode(Frame(Kind.REQUEST, Op.AUTH, seq, 0, arg, payload)))
            deadline = time.monotonic() + 2
            while time.monotonic() < deadline:
                frames = [f for f in decoder.feed(s.recv(4096)) if isinstance(f, Frame)]
                if frames:
                    return frames[0]
            raise AssertionError("no answer")

        host_nonce = bytes(NONCE_SIZE)
        with socket.create_connection((host, port), timeout=2) as s:
            decoder = Decoder()
            device_nonce = step(s, decoder, 1, 1, host_nonce).payload
            proof = host_proof(TOKEN, host_nonce, device_nonce)
            answer = step(s, decoder, 2, 2, proof)
            assert answer.kind == Kind.ACK
            assert hmac.compare_digest(answer.payload, device_proof(TOKEN, host_nonce, device_nonce))
        with socket.create_connection((host, port), timeout=2) as s:
            decoder = Decoder()
            assert step(s, decoder, 1, 1, host_nonce).payload != device_nonce
            replay = step(s, decoder, 2, 2, proof)
            assert (replay.kind, replay.reason) == (Kind.NACK, Nack.AUTH_FAILED)


def run_serve(*args: str, timeout: float = 60) -> tuple[str, subprocess.Popen]:
    """Start `python -m rcdevice_sim serve ARGS`; (first stdout line, process)."""
    proc = subprocess.Popen([sys.executable, "-m", "rcdevice_sim", "serve", "--memory-mib", "8", *args],
                            cwd=ROOT_DIR, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line: list[str] = []
    reader = threading.Thread(target=lambda: line.append(proc.stdout.readline()), daemon=True)
    reader.start()
    reader.join(timeout)
    return (line[0].strip() if line else ""), proc


def stop(proc: subprocess.Popen) -> str:
    proc.terminate()
    try:
        _, err = proc.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        _, err = proc.communicate(timeout=5)
    return err


def test_allow_remote_generates_a_token_and_prints_it_in_the_url_only() -> None:
    """Bound to 127.0.0.1 here (the test sends nothing off this machine); --allow-remote is
    what makes the token mandatory."""
    url, proc = run_serve("--tcp", "127.0.0.1:0", "--allow-remote")
    try:
        assert url.startswith("socket://127.0.0.1:") and "?token=" in url, url
        token = url.split("?token=")[1]
        assert len(token) >= 16
        with pytest.raises(TransportError, match="AUTH_REQUIRED"):
            open_transport(url.split("?")[0])
        open_transport(url).close()
    finally:
        err = stop(proc)
    assert token not in err, "the token is printed on stdout only, never in the log"


def test_a_short_token_is_refused_at_start() -> None:
    proc = subprocess.run([sys.executable, "-m", "rcdevice_sim", "serve", "--tcp", "127.0.0.1:0",
                           "--token", "short"], cwd=ROOT_DIR, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "at least 16 characters" in proc.stderr and not proc.stdout

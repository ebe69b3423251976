"""The door of a listening device server: a connection is a peer until its handshake holds.

One thread runs ``Gate.poll`` for the listener and every connection that has not yet become
the served host, with one selector, so a flood of connections, silent peers, half frames or
"RLRL..." never gets a thread, a device call or more than a bounded amount of work:

- the listener has a full backlog and each wakeup accepts every waiting connection;
- a peer has ``handshake_timeout`` seconds and HANDSHAKE_BYTES bytes to complete the
  handshake (AUTH when the server has a token, then INFO), else it is closed;
- at most MAX_PENDING peers wait at once; a connection beyond that closes the oldest one
  unanswered, so a flood of held connections cannot lock a newcomer out (each newcomer has
  until MAX_PENDING more connections arrive, or its timeout);
- a refused peer (a wrong or missing token, the device in use, a request out of turn) gets
  one NACK naming the reason, then its connection is shut down and closed after
  CLOSE_LINGER seconds (so the NACK is not lost to a reset).

A peer whose INFO arrives while no host is served is handed back by ``poll`` with that INFO,
for a LinkServer to answer (docs/link-protocol.md, section 8).
"""
from __future__ import annotations

import logging
import selectors
import socket
import time
from dataclasses import dataclass, field
from typing import Callable

from rchal.wire.auth import (NONCE_SIZE, PROOF_SIZE, STEP_CHALLENGE, STEP_PROOF, device_proof, host_proof,
                             new_nonce, proof_holds)
from rchal.wire.codec import MIN_PAYLOAD, Decoder, Frame, Kind, Nack, Op, encode

log = logging.getLogger("rcdevice_sim.serve")

HANDSHAKE_TIMEOUT = 3.0
"""Default seconds a connection has to complete its handshake (``serve --handshake-timeout``)."""
HANDSHAKE_BYTES = 4096
"""Bytes a peer may send before its handshake completes (the handshake takes under 200)."""
MAX_PENDING = 256
"""Connections that may wait for their handshake (or their close) at once."""
CLOSE_LINGER = 0.5
"""Seconds a refused connection stays half-open after its NACK, read and discarded."""
FLOOD_LOG_INTERVAL = 1.0
"""Seconds between two log lines about connections closed unanswered."""


@dataclass
class _Peer:
    sock: socket.socket
    name: str
    deadline: float
    decoder: Decoder = field(default_factory=lambda: Decoder(MIN_PAYLOAD))
    received: int = 0
    authed: bool = False
    host_nonce: bytes | None = None
    device_nonce: bytes | None = None
    last: tuple[Frame, bytes] | None = None  # the last request answered and its answer's bytes
    closing: bool = False


class Gate:
    """Accepts on ``listener`` and runs the handshake of every new connection.

    ``token`` (or None) is the shared secret a peer must prove; ``describe(sock, addr)``
    names a peer in the log and in refusals.
    """

    def __init__(self, listener: socket.socket, describe: Callable[[socket.socket, object], str], *,
                 token: str | None = None, handshake_timeout: float = HANDSHAKE_TIMEOUT) -> None:
        self.listener = listener
        self.describe = describe
        self.token = token
        self.handshake_timeout = handshake_timeout
        self.stats = dict.fromkeys(("accepted", "admitted", "refused", "dropped", "flooded"), 0)
        self._selector = selectors.DefaultSelector()
        listener.setblocking(False)
        self._selector.register(listener, selectors.EVENT_READ)
        self._peers: dict[int, _Peer] = {}
        self._flood_logged = (0.0, 0)

    def poll(self, timeout: float, busy_with: str | None) -> list[tuple[socket.socket, str, Frame]]:
        """Serve the door for up to ``timeout`` seconds; returns the peers admitted as hosts
        (at most one, and none while ``busy_with`` names the host being served), each with
        the INFO request that completed its handshake."""
        admitted: list[tuple[socket.socket, str, Frame]] = []
        for key, _ in self._selector.select(timeout):
            if key.fileobj is self.listener:
                self._accept()
                continue
            peer = self._peers.get(key.fd)
            if peer is not None:
                busy = busy_with or (admitted[0][1] if admitted else None)
                info = self._read(peer, busy)
                if info is not None:
                    self._forget(peer)
                    admitted.append((peer.sock, peer.name, info))
        now = time.monotonic()
        for peer in [p for p in self._peers.values() if now >= p.deadline]:
            if not peer.closing:
                self.stats["dropped"] += 1
                log.info("host %s dropped: no handshake within %.3g s (%d bytes received)", peer.name,
                         self.handshake_timeout, peer.received)
            self._close(peer)
        self._log_flood(now)
        return admitted

    def close(self) -> None:
        """Close every connection still at the door (not the listener)."""
        for peer in list(self._peers.values()):
            self._close(peer)
        self._selector.close()

    # connections
    def _accept(self) -> None:
        while True:
            try:
                sock, addr = self.listener.accept()
            except (BlockingIOError, InterruptedError):
                return
            except OSError as e:  # out of descriptors: leave the rest in the backlog for now
                log.warning("accept failed: %s", e)
                return
            self.stats["accepted"] += 1
            if len(self._peers) >= MAX_PENDING:
                self.stats["flooded"] += 1
                self._close(next(iter(self._peers.values())))
            sock.setblocking(False)
            peer = _Peer(sock, self.describe(sock, addr), time.monotonic() + self.handshake_timeout)
            self._peers[sock.fileno()] = peer
            self._selector.register(sock, selectors.EVENT_READ)

    def _read(self, peer: _Peer, busy_with: str | None) -> Frame | None:
        try:
            data = peer.sock.recv(HANDSHAKE_BYTES)
        except (BlockingIOError, InterruptedError):
            return None
        except OSError:
            data = b""
        if not data:
            if not peer.closing:
                self.stats["dropped"] += 1
                log.info("host %s gone (peer_closed) before its handshake (%d bytes received)", peer.name,
                         peer.received)
            self._close(peer)
            return None
        if peer.closing:
            return None
        peer.received += len(data)
        for item in peer.decoder.feed(data):
            if isinstance(item, Frame) and item.kind == Kind.REQUEST:
                info = self._request(peer, item, busy_with)
                if info is not None or peer.closing:
                    return info
        if peer.received > HANDSHAKE_BYTES:
            self.stats["dropped"] += 1
            log.info("host %s dropped: %d bytes without a handshake", peer.name, peer.received)
            self._close(peer)
        return None

    # the handshake
    def _request(self, peer: _Peer, req: Frame, busy_with: str | None) -> Frame | None:
        """Answer one request at the door; the INFO that admits the peer is returned instead."""
        if peer.last is not None and req == peer.last[0]:  # a retransmission
            self._send(peer, peer.last[1])
            return None
        if req.op == Op.AUTH:
            self._auth(peer, req)
            return None
        if req.op != Op.INFO or req.payload:
            self._refuse(peer, req, Nack.HANDSHAKE, f"expected INFO (or AUTH, with a token) as the first "
                                                    f"request on a connection, got opcode {req.op}")
        elif self.token is not None and not peer.authed:
            log.warning("refused host %s: no token (the server requires one)", peer.name)
            self._refuse(peer, req, Nack.AUTH_REQUIRED, "this device server requires a token: open the URL "
                                                        "it printed (socket://HOST:PORT?token=...)")
        elif busy_with is not None:
            log.info("refused host %s: host %s is connected", peer.name, busy_with)
            self._refuse(peer, req, Nack.IN_USE, f"device in use by another host ({busy_with}); "
                                                 f"one host at a time")
        else:
            self.stats["admitted"] += 1
            return req
        return None

    def _auth(self, peer: _Peer, req: Frame) -> None:
        if self.token is None:
            log.warning("refused host %s: it sent a token, this server takes none", peer.name)
            self._refuse(peer, req, Nack.AUTH_FAILED, "this device server takes no token (started without "
                                                      "--token); open it without ?token=")
        elif req.arg == STEP_CHALLENGE and len(req.payload) == NONCE_SIZE:
            peer.host_nonce, peer.device_nonce = req.payload, new_nonce()
            self._answer(peer, req, Kind.ACK, Nack.NONE, peer.device_nonce)
        elif req.arg == STEP_PROOF and len(req.payload) == PROOF_SIZE and peer.device_nonce is not None:
            if proof_holds(host_proof(self.token, peer.host_nonce, peer.device_nonce), req.payload):
                peer.authed = True
                self._answer(peer, req, Kind.ACK, Nack.NONE,
                             device_proof(self.token, peer.host_nonce, peer.device_nonce))
            else:
                log.warning("refused host %s: wrong token", peer.name)
                self._refuse(peer, req, Nack.AUTH_FAILED, "wrong token")
        else:
            self._refuse(peer, req, Nack.BAD_LENGTH, f"AUTH step {req.arg} with {len(req.payload)} payload "
                                                     f"bytes: expected step 1 with a {NONCE_SIZE}-byte nonce, "
                                                     f"then step 2 with a {PROOF_SIZE}-byte proof")

    def _answer(self, peer: _Peer, req: Frame, kind: Kind, reason: Nack, payload: bytes) -> None:
        wire = encode(Frame(kind, req.op, req.seq, req.addr, req.arg, payload, reason))
        peer.last = (req, wire)
        self._send(peer, wire)

    def _refuse(self, peer: _Peer, req: Frame, reason: Nack, message: str) -> None:
        """NACK ``req`` with ``message``, then shut the connection down (closed after CLOSE_LINGER)."""
        self.stats["refused"] += 1
        self._answer(peer, req, Kind.NACK, reason, message.encode())
        if peer.closing:  # the answer could not be sent
            return
        try:
            peer.sock.shutdown(socket.SHUT_WR)
        except OSError:
            pass
        peer.closing = True
        peer.deadline = time.monotonic() + CLOSE_LINGER

    def _send(self, peer: _Peer, wire: bytes) -> None:
        """Send a short answer without waiting: a peer that does not take it is closed."""
        try:
            sent = peer.sock.send(wire)
        except (BlockingIOError, InterruptedError):
            sent = 0
        except OSError:
            sent = -1
        if sent != len(wire):
            self._close(peer)

    def _forget(self, peer: _Peer) -> None:
        self._selector.unregister(peer.sock)
        del self._peers[peer.sock.fileno()]

    def _close(self, peer: _Peer) -> None:
        if self._peers.get(peer.sock.fileno()) is peer:
            self._forget(peer)
        peer.closing = True
        peer.sock.close()

    def _log_flood(self, now: float) -> None:
        last_time, last_count = self._flood_logged
        count = self.stats["flooded"]
        if count > last_count and now - last_time >= FLOOD_LOG_INTERVAL:
            log.warning("connection flood: the %d oldest connections waiting for their handshake closed "
                        "unanswered (at most %d wait)", count - last_count, MAX_PENDING)
            self._flood_logged = (now, count)

"""``python -m rcdevice_sim serve``: the device model in its own process, on a link.

One carrier per server, named by an option; the first line on stdout is the URL a host opens
(flushed, so a test or a script can start the server and read it), everything else is the
session log on stderr:

- ``--pty``: a pseudo-terminal; prints ``serial:///dev/pts/N?baud=3000000``. Hosts open it in turn; a
  host leaving is silence, as on a real line.
- ``--tcp HOST:PORT``: a TCP listener (port 0: the system picks one); prints
  ``socket://HOST:PORT`` (``?token=SECRET`` added when the server requires a token).
- ``--usbsim PATH``: a unix socket, the cable of the virtual USB device that the
  ``usbsim://`` transport's pyusb backend plugs in; prints ``usbsim://PATH``.

TCP and usbsim bind on this machine only unless ``--allow-remote`` is given, which requires a
token (``--token``, or a generated one): a host proves it in the handshake (an HMAC
challenge, rchal.wire.auth) and never sends it. On a listener every connection is a peer
at the gate (gate.py) until its handshake completes, so silent, slow or hostile peers cost
bounded work and never hold the device; one host at a time: a handshake completed while one
is served is answered NACK IN_USE with a message naming the host being served, so the
second host's LinkClient raises at once instead of timing out. A served host silent past
``--idle-timeout`` is dropped (hosts ping while idle). The device
(registers, memory, the static scene a driver uploaded) lives as long as the server, across
sessions, as a board does across host programs. A host that vanishes mid-frame ends its
session (the running device call is let finish); SIGTERM or SIGINT stops the server with exit
code 0 after the running call ends.
"""
from __future__ import annotations

import argparse
import logging
import math
import os
import signal
import socket
import string
import sys
import threading
import time
from typing import Callable

from rchal.wire.auth import new_token
from rchal.wire.codec import Op, prepare
from rchal.wire.protocol import PING_INTERVAL

from ..factory import create_device
from .gate import HANDSHAKE_TIMEOUT, Gate
from .server import EndReason, LinkServer
from .streams import SocketStream, is_loopback, listen_tcp, listen_unix, pty_stream

log = logging.getLogger("rcdevice_sim.serve")

ACCEPT_POLL = 0.05
"""Seconds the accept loop blocks before it looks at the stop flag and the session."""
IDLE_TIMEOUT = 10.0
"""Default seconds a served TCP/usbsim host may stay silent (hosts PING every 2 s when idle)."""
PTY_IDLE = 5.0
"""Seconds of silence on a pty after which the session is logged as ended."""
PTY_BAUD = 3_000_000
"""Baud rate the printed serial:// URL names: a pty has no line rate, but the host sizes its
frames to 50 ms of wire time, and 3 Mbaud (a fast USB-UART) gives 14912-byte payloads."""
MIN_TOKEN = 16
"""Shortest token accepted: a shared secret guessed online is the only way in."""
TOKEN_CHARS = frozenset(string.ascii_letters + string.digits + "-_.~")
"""Characters a token may hold: those a URL query carries unescaped."""
STOP_JOIN = 120.0
"""Seconds to wait for a running device call (a frame) to end on SIGTERM."""


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m rcdevice_sim serve",
                                description="Serve the RayCore 1000 device model on a link "
                                            "(docs/link-protocol.md).")
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--pty", action="store_true", help="on a pseudo-terminal (serial://)")
    where.add_argument("--tcp", metavar="HOST:PORT", help="on a TCP port (socket://); port 0 picks one")
    where.add_argument("--usbsim", metavar="PATH", help="on a unix socket, the virtual USB device (usbsim://)")
    p.add_argument("--allow-remote", action="store_true",
                   help="allow a TCP address other than loopback; requires a token (--token, or one is "
                        "generated and printed in the URL)")
    p.add_argument("--token", metavar="SECRET",
                   help=f"shared secret a TCP host must prove (HMAC challenge, never sent): at least "
                        f"{MIN_TOKEN} URL-safe characters; hosts open socket://HOST:PORT?token=SECRET")
    p.add_argument("--handshake-timeout", type=_positive, default=HANDSHAKE_TIMEOUT, metavar="S",
                   help=f"drop a TCP/usbsim connection that has not completed its handshake within S "
                        f"seconds (default {HANDSHAKE_TIMEOUT:g})")
    p.add_argument("--precision", default="f24", help="precision variant: f24 (default), f64, f24x, f32")
    p.add_argument("--memory-mib", type=int, default=256, help="device memory in MiB (default 256)")
    p.add_argument("--clock-mhz", type=int, metavar="MHZ",
                   help="the board clock the model stands for (announced in INFO and SIMX.clock_mhz; "
                        "default 100): the model paces its frames to it and reports their measured "
                        "time as tick_count (docs/cluster.md)")
    p.add_argument("--threads", type=int, metavar="N",
                   help="numba threads of the device's kernels (default: numba's); given, tick_count "
                        "is the measured frame time, as with --clock-mhz")
    p.add_argument("--idle-timeout", type=_non_negative, default=IDLE_TIMEOUT, metavar="S",
                   help=f"drop a served TCP/usbsim host silent for S seconds (hosts ping every "
                        f"{PING_INTERVAL:g} s when idle; default {IDLE_TIMEOUT:g}, 0: never)")
    p.add_argument("--quiet", action="store_true", help="log warnings only")
    return p


def _positive(text: str) -> float:
    value = _non_negative(text)
    if value == 0:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a positive number of seconds")
    return value


def _non_negative(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a number of seconds") from None
    if not math.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a finite number of seconds >= 0")
    return value


def _check_token(token: str) -> str:
    if len(token) < MIN_TOKEN or not set(token) <= TOKEN_CHARS:
        raise ValueError(f"--token: expected at least {MIN_TOKEN} characters among A-Z a-z 0-9 - _ . ~ "
                         f"(it goes into the URL's query); got {len(token)} characters")
    return token


def _parse_hostport(text: str) -> tuple[str, int]:
    host, sep, port = text.rpartition(":")
    host = host.strip("[]")
    if not sep or not host or not port.isdigit() or not 0 <= int(port) <= 65535:
        raise ValueError(f"--tcp {text!r}: expected HOST:PORT, e.g. 127.0.0.1:5555 (port 0 picks one)")
    return host, int(port)


class Session:
    """Numbers one host's session and logs how it went."""

    count = 0

    def __init__(self, peer: str) -> None:
        Session.count += 1
        self.number, self.peer, self.t0 = Session.count, peer, time.monotonic()
        log.info("session %d: host %s connected", self.number, peer)

    def ended(self, reason: EndReason | str, server: LinkServer) -> None:
        s = server.stats
        ops = ", ".join(f"{k} {v}" for k, v in sorted(server.ops.items(), key=lambda kv: -kv[1])) or "none"
        log.info("session %d: host %s gone (%s) after %.1f s: %d requests (%s); %d duplicates, %d nacks, "
                 "%d crc errors, %d garbage bytes, %d busy sent", self.number, self.peer,
                 getattr(reason, "value", reason), time.monotonic() - self.t0, s["requests"], ops,
                 s["duplicates"], s["nacks"], s["crc_errors"], s["garbage_bytes"], s["busy_sent"])


def serve_listener(device, listener: socket.socket, stop: threading.Event,
                   idle_timeout: float | None, describe: Callable[[socket.socket, object], str], *,
                   token: str | None = None, handshake_timeout: float = HANDSHAKE_TIMEOUT) -> None:
    """Serve one host at a time until ``stop``: the gate runs every connection's handshake
    and hands over the first to complete it while no host is served."""
    gate = Gate(listener, describe, token=token, handshake_timeout=handshake_timeout)
    active: tuple[threading.Thread, threading.Event, str] | None = None
    try:
        while not stop.is_set():
            if active and active[1].is_set():
                active = None
            for sock, peer, info in gate.poll(ACCEPT_POLL, active[2] if active else None):
                done = threading.Event()
                thread = threading.Thread(target=_session, args=(device, sock, peer, info, stop, idle_timeout, done),
                                          name="session", daemon=True)
                thread.start()
                active = (thread, done, peer)
    finally:
        gate.close()
        if active:
            active[0].join(STOP_JOIN)


def _session(device, sock: socket.socket, peer: str, info, stop: threading.Event,
             idle_timeout: float | None, done: threading.Event) -> None:
    """One host's session: a LinkServer on its connection, starting with its INFO. ``done`` is
    set before the connection closes, so a host that sees the close and reconnects finds
    the device free."""
    session = Session(peer)
    stream = SocketStream(sock)
    server = LinkServer(device, stream, pending=[info])
    try:
        reason = server.serve_forever(stop, idle_timeout=idle_timeout)
    except Exception as e:  # a bug in the server: log it, keep serving the next host
        log.exception("session %d: server error", session.number)
        reason = f"error: {type(e).__name__}"
    finally:
        done.set()
        stream.close()
    session.ended(reason, server)


def serve_pty(device, stop: threading.Event, announce: Callable[[str], None]) -> None:
    """One LinkServer on a pty for the server's life; a session is logged per host."""
    stream, path = pty_stream()
    announce(f"serial://{path}?baud={PTY_BAUD}")
    try:
        while not stop.is_set():
            server = LinkServer(device, stream)
            state: dict = {}

            def on_request(req, server=server, state=state):
                if req.op == Op.INFO and "session" in state:  # INFO: a new host on the line
                    state.pop("session").ended("new host", server)
                if "session" not in state:
                    state["session"] = Session(path)

            server.on_request = on_request
            reason = server.serve_forever(stop, idle_timeout=PTY_IDLE)
            if "session" in state:
                state["session"].ended("idle" if reason is EndReason.IDLE else reason, server)
    finally:
        stream.close()


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(stream=sys.stderr, level=logging.WARNING if args.quiet else logging.INFO,
                        format="rcdevice_sim serve %(asctime)s %(message)s")
    try:
        device = create_device(precision=args.precision, memory_mib=args.memory_mib,
                               clock_mhz=args.clock_mhz, threads=args.threads)
    except ValueError as e:
        print(f"rcdevice_sim serve: {e}", file=sys.stderr)
        return 2
    prepare()  # the decoder's compiled scan, before a host's bytes need it
    stop = threading.Event()

    def on_signal(signum, _frame):
        log.info("%s: stopping", signal.Signals(signum).name)
        stop.set()

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)

    announced: list[str] = []

    def announce(url: str, token: str | None = None) -> None:
        announced.append(url)
        log.info("serving %s (%s, %d MiB) at %s%s", "the device model", args.precision, args.memory_mib, url,
                 " (token required: see the URL on stdout)" if token else "")
        print(f"{url}?token={token}" if token else url, flush=True)

    cleanup: list[Callable[[], None]] = []
    try:
        if args.pty:
            _run_in_thread(lambda: serve_pty(device, stop, announce), stop)
            return 0
        idle = args.idle_timeout or None
        if args.token is not None and args.tcp is None:
            print("rcdevice_sim serve: --token: only a --tcp server takes a token", file=sys.stderr)
            return 2
        if args.tcp is not None:
            host, port = _parse_hostport(args.tcp)
            if not args.allow_remote and not is_loopback(host):
                print(f"rcdevice_sim serve: --tcp {args.tcp}: {host} is not a loopback address; pass "
                      f"--allow-remote to serve other machines (a token is then required)", file=sys.stderr)
                return 2
            token = _check_token(args.token) if args.token is not None else None
            if args.allow_remote and token is None:
                token = new_token()
            listener = listen_tcp(host, port)
            cleanup.append(listener.close)
            bound = listener.getsockname()
            shown = f"[{bound[0]}]" if ":" in bound[0] else bound[0]
            announce(f"socket://{shown}:{bound[1]}", token)
            describe = lambda conn, addr: f"{addr[0]}:{addr[1]}"  # noqa: E731
            _run_in_thread(lambda: serve_listener(device, listener, stop, idle, describe, token=token,
                                                  handshake_timeout=args.handshake_timeout), stop)
            return 0
        else:
            path = os.path.abspath(args.usbsim)
            listener = listen_unix(path)
            cleanup += [listener.close, lambda: os.path.exists(path) and os.unlink(path)]
            announce(f"usbsim://{path}")
            counter = iter(range(1, 1 << 30))
            describe = lambda conn, addr: f"usbsim#{next(counter)}"  # noqa: E731
        _run_in_thread(lambda: serve_listener(device, listener, stop, idle, describe,
                                              handshake_timeout=args.handshake_timeout), stop)
        return 0
    except (OSError, ValueError) as e:
        print(f"rcdevice_sim serve: {e}", file=sys.stderr)
        return 2
    finally:
        for fn in reversed(cleanup):
            try:
                fn()
            except OSError:
                pass
        if announced:
            log.info("stopped serving %s", announced[0])


def _run_in_thread(target: Callable[[], None], stop: threading.Event) -> None:
    """Run ``target`` in a thread while the main thread stays free to take signals."""
    failure: list[BaseException] = []

    def body():
        try:
            target()
        except BaseException as e:  # handed to the main thread
            failure.append(e)
        finally:
            stop.set()

    t = threading.Thread(target=body, name="serve", daemon=True)
    t.start()
    while t.is_alive():
        stop.wait(0.2)
        if stop.is_set():
            t.join(STOP_JOIN)
            break
    if failure:
        raise failure[0]

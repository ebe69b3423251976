"""``python -m rcdevice_sim serve``: the device model in its own process, on a link.

One carrier per server, named by an option; the first line on stdout is the URL a host opens
(flushed, so a test or a script can start the server and read it), everything else is the
session log on stderr:

- ``--pty``: a pseudo-terminal; prints ``serial:///dev/pts/N?baud=3000000``. Hosts open it in turn; a
  host leaving is silence, as on a real line.
- ``--tcp HOST:PORT``: a TCP listener (port 0: the system picks one); prints
  ``socket://HOST:PORT``.
- ``--usbsim PATH``: a unix socket, the cable of the virtual USB device that the
  ``usbsim://`` transport's pyusb backend plugs in; prints ``usbsim://PATH``.

TCP and usbsim bind on this machine only unless ``--allow-remote`` is given (there is no
authentication on the link). One host at a time: a second connection while one is served is
refused, each of its requests answered NACK IN_USE with a message naming the host being
served, so the second host's LinkClient raises at once instead of timing out. The device
(registers, memory, the static scene a driver uploaded) lives as long as the server, across
sessions, as a board does across host programs. A host that vanishes mid-frame ends its
session (the running device call is let finish); SIGTERM or SIGINT stops the server with exit
code 0 after the running call ends.
"""
from __future__ import annotations

import argparse
import logging
import os
import select
import signal
import socket
import sys
import threading
import time
from typing import Callable

from rchal.wire.codec import Op

from ..factory import create_device
from .server import EndReason, LinkServer, refuse
from .streams import SocketStream, is_loopback, listen_tcp, listen_unix, pty_stream

log = logging.getLogger("rcdevice_sim.serve")

ACCEPT_POLL = 0.1
"""Seconds the accept loop blocks before it looks at the stop flag."""
PTY_IDLE = 5.0
"""Seconds of silence on a pty after which the session is logged as ended."""
REFUSE_LINGER = 1.0
"""Seconds a refused host's requests are answered NACK IN_USE before its connection closes."""
PTY_BAUD = 3_000_000
"""Baud rate the printed serial:// URL names: a pty has no line rate, but the host sizes its
frames to 50 ms of wire time, and 3 Mbaud (a fast USB-UART) gives 14912-byte payloads."""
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
                   help="allow a TCP address other than loopback (the link has no authentication)")
    p.add_argument("--precision", default="f24", help="precision variant: f24 (default), f64, f24x, f32")
    p.add_argument("--memory-mib", type=int, default=256, help="device memory in MiB (default 256)")
    p.add_argument("--idle-timeout", type=float, default=None, metavar="S",
                   help="end a TCP/usbsim session after S seconds without a request (default: never)")
    p.add_argument("--quiet", action="store_true", help="log warnings only")
    return p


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
                   idle_timeout: float | None, describe: Callable[[socket.socket, object], str]) -> None:
    """Accept hosts one at a time until ``stop``; refuse (NACK IN_USE) the ones that overlap."""
    active: list[tuple[threading.Thread, str]] = []
    listener.setblocking(False)
    while not stop.is_set():
        if active and not active[0][0].is_alive():
            active.clear()
        ready, _, _ = select.select([listener], [], [], ACCEPT_POLL)
        if not ready:
            continue
        try:
            conn, addr = listener.accept()
        except (BlockingIOError, InterruptedError):
            continue
        peer = describe(conn, addr)
        stream = SocketStream(conn)
        if active:
            log.warning("refusing host %s: host %s is connected", peer, active[0][1])
            threading.Thread(target=_refuse, args=(stream, peer, active[0][1]), daemon=True,
                             name="refuse").start()
            continue

        def run(stream=stream, peer=peer):
            session = Session(peer)
            server = LinkServer(device, stream)
            try:
                reason = server.serve_forever(stop, idle_timeout=idle_timeout)
            except Exception as e:  # a bug in the server: log it, keep serving the next host
                log.exception("session %d: server error", session.number)
                reason = f"error: {type(e).__name__}"
            finally:
                stream.close()
            session.ended(reason, server)

        t = threading.Thread(target=run, name="session", daemon=True)
        t.start()
        active.append((t, peer))
    for t, _ in active:
        t.join(STOP_JOIN)


def _refuse(stream: SocketStream, peer: str, busy_with: str) -> None:
    n = refuse(stream, f"device in use by another host ({busy_with}); one host at a time", REFUSE_LINGER)
    stream.close()
    log.info("refused host %s (%d requests answered IN_USE)", peer, n)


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
        device = create_device(precision=args.precision, memory_mib=args.memory_mib)
    except ValueError as e:
        print(f"rcdevice_sim serve: {e}", file=sys.stderr)
        return 2
    stop = threading.Event()

    def on_signal(signum, _frame):
        log.info("%s: stopping", signal.Signals(signum).name)
        stop.set()

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)

    announced: list[str] = []

    def announce(url: str) -> None:
        announced.append(url)
        log.info("serving %s (%s, %d MiB) at %s", "the device model", args.precision, args.memory_mib, url)
        print(url, flush=True)

    cleanup: list[Callable[[], None]] = []
    try:
        if args.pty:
            _run_in_thread(lambda: serve_pty(device, stop, announce), stop)
            return 0
        if args.tcp is not None:
            host, port = _parse_hostport(args.tcp)
            if not args.allow_remote and not is_loopback(host):
                print(f"rcdevice_sim serve: --tcp {args.tcp}: {host} is not a loopback address; the link "
                      f"has no authentication, pass --allow-remote to serve other machines", file=sys.stderr)
                return 2
            listener = listen_tcp(host, port)
            cleanup.append(listener.close)
            bound = listener.getsockname()
            shown = f"[{bound[0]}]" if ":" in bound[0] else bound[0]
            announce(f"socket://{shown}:{bound[1]}")
            describe = lambda conn, addr: f"{addr[0]}:{addr[1]}"  # noqa: E731
        else:
            path = os.path.abspath(args.usbsim)
            listener = listen_unix(path)
            cleanup += [listener.close, lambda: os.path.exists(path) and os.unlink(path)]
            announce(f"usbsim://{path}")
            counter = iter(range(1, 1 << 30))
            describe = lambda conn, addr: f"usbsim#{next(counter)}"  # noqa: E731
        _run_in_thread(lambda: serve_listener(device, listener, stop, args.idle_timeout, describe), stop)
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

"""The same frames over every transport, each remote device in its own server process
(``python -m rcdevice_sim serve``): a pty opened as a serial port, TCP through pyserial's
``socket://``, and pyusb on the virtual USB device of ``usbsim://``; then a noisy cable, a
pulled cable, and the server's behaviour with hosts that vanish, overlap or signal it.

Every server started here is stopped in teardown (SIGTERM, then SIGKILL), every wait is
bounded, and the frames are compared bit for bit with inproc://.
"""
from __future__ import annotations

import math
import os
import select
import signal
import socket
import subprocess
import sys
import threading
import time
from contextlib import contextmanager

import numpy as np
import pytest

from rcddk.driver import Driver
from rcddk.scene import POINT, Camera, Light, Material, TriangleSet
from rchal import open_hal
from rchal.hal import Hal
from rchal.link.host import LinkClient
from rchal.link.streams import open_serial_stream
from rchal.testing import FaultyRelay, pipe_pair
from rchal.transport import LinkTimeout, TransportError
from rchal.url import open_transport
from rchal.wire.codec import Frame, Kind, Op, encode

pytestmark = pytest.mark.e2e
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
URL_WAIT = 60.0
"""Seconds a server may take to print its URL (imports numba and the device model)."""
FRAME_BUDGET = 60.0
"""Seconds one request may take on the links of these tests (a first frame that compiles)."""
NO_REPORT = ("frame_count",)
"""Counters that differ between devices for reasons other than the frame (frames served so far)."""


# scenes ---------------------------------------------------------------------------------------
def sphere(n: int, radius: float, centre) -> np.ndarray:
    """A UV sphere of 4 n^2 triangles, (T, 3, 3) float32."""
    th = np.linspace(0, np.pi, n + 1)
    ph = np.linspace(0, 2 * np.pi, 2 * n + 1)
    p = np.stack([np.sin(th)[:, None] * np.cos(ph)[None], np.cos(th)[:, None] * np.ones_like(ph)[None],
                  np.sin(th)[:, None] * np.sin(ph)[None]], -1) * radius + np.asarray(centre, float)
    a, b, c, d = p[:-1, :-1], p[1:, :-1], p[1:, 1:], p[:-1, 1:]
    return np.concatenate([np.stack([a, b, c], -2).reshape(-1, 3, 3),
                           np.stack([a, c, d], -2).reshape(-1, 3, 3)]).astype(np.float32)


def cube(centre, half: float) -> np.ndarray:
    """12 triangles of an axis-aligned cube."""
    c = np.asarray(centre, np.float32)
    v = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], np.float32) * half + c
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return np.array([[v[a], v[b], v[cc]] for a, b, cc, d in faces for a, b, cc in ((a, b, cc), (a, cc, d))],
                    np.float32)


def setup_scene(driver: Driver, spheres: int = 2, rings: int = 24) -> None:
    """A floor and ``spheres`` spheres of 4 rings^2 triangles each, two lights, shadows."""
    w, h = driver.width, driver.height
    near, fovy = 0.1, 50.0
    view_h = 2 * near * math.tan(math.radians(fovy / 2))
    driver.camera = Camera(eye=(0, 1.5, 4), center=(0, 0, 0), up=(0, 1, 0), near=near,
                           view_width=view_h * w / h, view_height=view_h)
    driver.options.background = (0.1, 0.1, 0.2)
    driver.set_material(1, Material(ambient=(0.1, 0.1, 0.1), diffuse=(0.8, 0.8, 0.7)))
    driver.set_material(2, Material(ambient=(0.2, 0, 0), diffuse=(0.9, 0.2, 0.1), specular=(1, 1, 1),
                                    specular_level=1.0, shininess=20.0))
    driver.set_material(3, Material(ambient=(0, 0.1, 0.2), diffuse=(0.1, 0.4, 0.9)))
    driver.lights = [Light(type=POINT, position=(2, 3, 3), ambient=(0.3, 0.3, 0.3), diffuse=(0.8, 0.8, 0.8)),
                     Light(type=POINT, position=(-3, 2, 1), diffuse=(0.4, 0.4, 0.5))]
    floor = np.array([[[-4, -1, -4], [4, -1, 4], [4, -1, -4]], [[-4, -1, -4], [-4, -1, 4], [4, -1, 4]]],
                     np.float32)
    balls = [sphere(rings, 0.6, (1.6 * k - 0.8 * (spheres - 1), -0.4, -0.5)) for k in range(spheres)]
    tris = np.concatenate([floor, *balls])
    driver.set_static(TriangleSet(tris, material=np.array([1, 1] + [2] * (len(tris) - 2))))


def dynamic(frame: int) -> TriangleSet:
    """A cube that moves across the scene, one step per frame."""
    x = -1.5 + 0.37 * (frame % 9)
    tris = cube((x, 0.3 + 0.05 * (frame % 3), 0.8), 0.3)
    return TriangleSet(tris, material=np.full(len(tris), 3))


def render_frames(url_or_hal, width: int, height: int, frames: int, **scene) -> tuple[list, list]:
    """(images, reports) of ``frames`` frames of the scene with the moving cube."""
    hal = url_or_hal if isinstance(url_or_hal, Hal) else open_hal(url_or_hal)
    try:
        driver = Driver(hal, width, height)
        setup_scene(driver, **scene)
        images, reports = [], []
        for f in range(frames):
            images.append(driver.render(dynamic(f)))
            reports.append({k: v for k, v in driver.report().items() if k not in NO_REPORT})
        return images, reports
    finally:
        hal.close()


# servers --------------------------------------------------------------------------------------
class Server:
    """A ``python -m rcdevice_sim serve`` process and the URL it printed."""

    def __init__(self, *args: str) -> None:
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        self.proc = subprocess.Popen([sys.executable, "-m", "rcdevice_sim", "serve", *args], cwd=ROOT,
                                     env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.log: list[str] = []
        self._log_thread = threading.Thread(target=self._drain, daemon=True)
        self._log_thread.start()
        ready, _, _ = select.select([self.proc.stdout], [], [], URL_WAIT)
        self.url = self.proc.stdout.readline().strip() if ready else ""
        if not self.url:
            self.stop()
            raise AssertionError(f"server {args} printed no URL within {URL_WAIT} s; log:\n"
                                 + "".join(self.log))

    def _drain(self) -> None:
        for line in self.proc.stderr:
            self.log.append(line)

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self, timeout: float = 15.0) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        self._log_thread.join(5)
        return self.proc.returncode

    def count_log(self, text: str) -> int:
        return sum(text in line for line in list(self.log))

    def wait_for_log(self, text: str, timeout: float = 5.0, count: int = 1) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.count_log(text) >= count:
                return True
            time.sleep(0.02)
        return False


@pytest.fixture(scope="module")
def servers(tmp_path_factory):
    """One server per remote transport for the module (started together, stopped at the end)."""
    sock = str(tmp_path_factory.mktemp("usbsim") / "rc.sock")
    started: dict[str, Server] = {}
    try:
        for name, args in (("serial", ("--pty",)), ("socket", ("--tcp", "127.0.0.1:0")),
                           ("usbsim", ("--usbsim", sock))):
            started[name] = Server(*args)
        yield started
    finally:
        for s in started.values():
            s.stop()


@pytest.fixture(scope="module")
def reference():
    """The frames and counters of inproc://: what every transport must reproduce."""
    return render_frames("inproc://", 160, 120, 3)


def connect(url: str, timeout: float = 3.0, **options):
    """A transport on ``url``, retried while the server still finishes the previous host.

    Requests may take up to a minute (``FRAME_BUDGET``): a server whose numba cache is cold
    compiles its kernels inside the first frame, keeping the link alive with BUSY frames.
    """
    options = {"timeout": FRAME_BUDGET, **options}
    query = "&".join(f"{k}={v}" for k, v in options.items())
    deadline = time.monotonic() + timeout
    while True:
        try:
            return open_transport(url + ("&" if "?" in url else "?") + query)
        except TransportError as e:
            if "in use" not in str(e) or time.monotonic() > deadline:
                raise
            time.sleep(0.05)


# the same frames everywhere -------------------------------------------------------------------
@pytest.mark.parametrize("transport", ["inproc", "serial", "socket", "usbsim"])
def test_three_frames_are_bit_identical_on_every_transport(transport, servers, reference) -> None:
    if transport == "inproc":
        hal = open_hal("inproc://")
    else:
        url = servers[transport].url
        assert url.startswith({"serial": "serial:///dev/", "socket": "socket://127.0.0.1:",
                               "usbsim": "usbsim:///"}[transport])
        hal = Hal(connect(url))
    images, reports = render_frames(hal, 160, 120, 3)
    ref_images, ref_reports = reference
    assert images[0].shape == (120, 160, 3)
    assert len({img.tobytes() for img in images}) == 3, "the cube moved: three different frames"
    for k, (img, ref) in enumerate(zip(images, ref_images, strict=True)):
        assert np.array_equal(img, ref), f"{transport}: frame {k} differs from inproc in " \
                                         f"{int((img != ref).any(-1).sum())} pixels"
    assert reports == ref_reports
    assert reports[0]["ray_count_0"] == 160 * 120 and reports[0]["error_code"] == 0


# a noisy cable --------------------------------------------------------------------------------
def test_100_frames_through_a_noisy_cable_are_bit_identical(servers) -> None:
    """Byte error rate 1e-3 (drops, flips, duplicates, delays) between host and a TCP server."""
    frames = 100
    ref_images, _ = render_frames("inproc://", 32, 24, frames, spheres=1, rings=8)
    host_end, relay_host = pipe_pair()
    relay_dev = open_serial_stream(servers["socket"].url)
    relay = FaultyRelay(relay_host, relay_dev, byte_error_rate=1e-3, seed=7,
                        weights={"drop": 1, "flip": 1, "duplicate": 1, "delay": 0.2}, delay=0.01).start()
    try:
        # small frames so that most survive the noise; a short per-try deadline on loopback
        client = connect_through(host_end, reply_timeout=0.03, retries=15, max_payload=256,
                                 timeout=FRAME_BUDGET)
        images, _ = render_frames(Hal(client), 32, 24, frames, spheres=1, rings=8)
    finally:
        relay.close()
    bad = [k for k in range(frames) if not np.array_equal(images[k], ref_images[k])]
    assert not bad, f"frames {bad[:10]} differ from inproc"
    faults = {k: relay.injected[k] for k in ("drop", "flip", "duplicate", "delay")}
    assert sum(faults.values()) >= 100 and min(faults[k] for k in ("drop", "flip", "duplicate")) >= 10, faults
    assert client.stats["retries"] >= 50 and client.stats["crc_errors"] > 0, client.stats


def connect_through(stream, **options) -> LinkClient:
    """A LinkClient on an already connected stream (the relay's host end)."""
    return LinkClient(stream, url="relay", **options)


# a pulled cable -------------------------------------------------------------------------------
def test_a_cable_pulled_mid_frame_is_reported_within_2_s_and_the_server_serves_the_next_host(servers) -> None:
    server = servers["socket"]
    host_end, relay_host = pipe_pair()
    relay = FaultyRelay(relay_host, open_serial_stream(server.url)).start()
    try:
        hal = Hal(connect_through(host_end, timeout=FRAME_BUDGET))
        driver = Driver(hal, 160, 120)
        setup_scene(driver)
        driver.render(dynamic(0))
        before = relay.injected["forwarded"]
        driver.render(dynamic(1))
        per_frame = relay.injected["forwarded"] - before
        relay.pull_after_bytes = relay.injected["forwarded"] + per_frame // 2  # mid-readback
        with pytest.raises(LinkTimeout, match="is the link dead"):
            driver.render(dynamic(2))
        assert relay.pulled_at is not None and time.monotonic() - relay.pulled_at < 2.0
        hal.close()
    finally:
        relay.close()
    assert server.alive()
    images, _ = render_frames(Hal(connect(server.url)), 160, 120, 1)
    ref, _ = render_frames("inproc://", 160, 120, 1)
    assert np.array_equal(images[0], ref[0])


# the server -----------------------------------------------------------------------------------
VICTIM = """
import numpy as np
from rchal import open_hal
from rcddk.driver import Driver
from rcddk.scene import Camera, Light, Material, TriangleSet
d = Driver(open_hal(%r), 1024, 768)
d.camera = Camera(eye=(0, 1, 4), center=(0, 0, 0), near=0.1, view_width=0.12, view_height=0.09)
d.lights = [Light(position=(2, 3, 3), ambient=(0.2, 0.2, 0.2))]
floor = np.array([[[-3, -1, -3], [3, -1, 3], [3, -1, -3]],
                  [[-3, -1, -3], [-3, -1, 3], [3, -1, 3]]], np.float32)
d.set_static(TriangleSet(floor))
for k in range(1000):
    tri = np.array([[[0, 1, 0], [-1, -1, 0], [1, -1, 0]]], np.float32) + np.float32(0.01 * k)
    d.render(TriangleSet(tri))
    if k == 0:
        print("go", flush=True)
"""
"""A host program that renders 1024x768 frames back to back until it is killed."""


@contextmanager
def own_server(*args: str):
    server = Server(*args)
    try:
        yield server
    finally:
        server.stop()


def test_hosts_that_vanish_mid_frame_leave_the_server_serving(servers) -> None:
    server = servers["socket"]
    host, port = server.url.removeprefix("socket://").rsplit(":", 1)
    before = server.count_log("gone (peer_closed)")
    # 1. a host that stops in the middle of a link frame
    with socket.create_connection((host, int(port)), timeout=2) as s:
        s.sendall(encode(Frame(Kind.REQUEST, Op.MEM_WRITE, 1, payload=bytes(9000)))[:3000])
    # 2. a host process killed while its frame renders or reads back
    code = VICTIM % (f"{server.url}?timeout={FRAME_BUDGET}",)
    victim = subprocess.Popen([sys.executable, "-c", code], cwd=ROOT, stdout=subprocess.PIPE, text=True)
    try:
        ready, _, _ = select.select([victim.stdout], [], [], 60)
        assert ready and victim.stdout.readline().strip() == "go"
        time.sleep(0.25)  # within a frame: upload, render or readback
        victim.kill()
        victim.wait(5)
    finally:
        if victim.poll() is None:
            victim.kill()
            victim.wait(5)
    assert server.wait_for_log("gone (peer_closed)", 10, count=before + 2), "".join(server.log)
    assert server.alive()
    images, _ = render_frames(Hal(connect(server.url, timeout=10)), 160, 120, 1)
    ref, _ = render_frames("inproc://", 160, 120, 1)
    assert np.array_equal(images[0], ref[0])


def test_a_second_host_is_refused_with_a_reason_while_one_is_connected(servers) -> None:
    """One host at a time: the second's requests are answered NACK IN_USE, so it fails at once."""
    for name in ("socket", "usbsim"):
        url = servers[name].url
        first = connect(url)
        t0 = time.monotonic()
        with pytest.raises(TransportError, match="IN_USE.*in use by another host"):
            open_transport(url)
        assert time.monotonic() - t0 < 1.0
        first.close()
        connect(url).close()  # served once the first has gone


def test_sigterm_stops_the_server_cleanly_even_with_a_host_connected(tmp_path) -> None:
    for args in (("--tcp", "127.0.0.1:0"), ("--usbsim", str(tmp_path / "s.sock")), ("--pty",)):
        with own_server(*args) as server:
            client = connect(server.url)
            client.read_regs(0, 4)
            t0 = time.monotonic()
            server.proc.send_signal(signal.SIGTERM)
            assert server.proc.wait(10) == 0 and time.monotonic() - t0 < 5
            assert server.wait_for_log("stopped", 2), "".join(server.log)
            client.close()
    assert not (tmp_path / "s.sock").exists(), "the usbsim socket is removed on exit"


def test_the_server_binds_loopback_only_unless_told() -> None:
    proc = subprocess.run([sys.executable, "-m", "rcdevice_sim", "serve", "--tcp", "0.0.0.0:0"], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "--allow-remote" in proc.stderr and not proc.stdout

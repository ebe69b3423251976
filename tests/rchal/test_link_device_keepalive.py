"""A long frame of the real device model over the link: the LinkServer's keepalive thread must
keep running while the render kernels work, or every frame longer than the dead-link bound
(1.5 s) would be reported as a dead link. numba releases the GIL inside a ``parallel=True``
region; a long kernel compiled without that (or without ``nogil=True``) would fail here."""
from __future__ import annotations

import math
import threading
import time

import numpy as np

from rcddk.driver import Driver
from rcddk.scene import POINT, Camera, Light, Material, TriangleSet
from rcdevice_sim import Device
from rcdevice_sim.serve.server import LinkServer
from rchal.hal import Hal
from rchal.link.host import LinkClient
from rchal.testing import pipe_pair
from rchal.wire.bytestream import ByteStream


class ArrivalLog(ByteStream):
    """Host stream that records when bytes arrive."""

    def __init__(self, inner: ByteStream) -> None:
        self.inner, self.times = inner, []

    def write(self, data: bytes) -> None:
        self.inner.write(data)

    def read(self, max_bytes: int, timeout: float) -> bytes:
        data = self.inner.read(max_bytes, timeout)
        if data:
            self.times.append(time.monotonic())
        return data

    def close(self) -> None:
        self.inner.close()


def ball(n: int, r: float, c) -> np.ndarray:
    th, ph = np.linspace(0, np.pi, n + 1), np.linspace(0, 2 * np.pi, 2 * n + 1)
    p = np.stack([np.sin(th)[:, None] * np.cos(ph)[None], np.cos(th)[:, None] * np.ones_like(ph)[None],
                  np.sin(th)[:, None] * np.sin(ph)[None]], -1) * r + np.asarray(c, float)
    a, b, cc, d = p[:-1, :-1], p[1:, :-1], p[1:, 1:], p[:-1, 1:]
    return np.concatenate([np.stack([a, b, cc], -2).reshape(-1, 3, 3),
                           np.stack([a, cc, d], -2).reshape(-1, 3, 3)]).astype(np.float32)


LOADS = ((2048, 1024, 4, 0.0), (2048, 2048, 4, 0.0), (2048, 2048, 8, 0.5))
"""(width, height, lights, reflectance) tried in turn until a frame renders for MIN_RENDER s,
so the test keeps its meaning as the kernels get faster."""
MIN_RENDER = 0.6
MAX_SILENCE = 0.5


def test_keepalives_flow_while_a_long_frame_renders() -> None:
    host_end, device_end = pipe_pair()
    server = LinkServer(Device(), device_end)
    stop = threading.Event()
    thread = threading.Thread(target=server.serve_forever, args=(stop,), daemon=True)
    thread.start()
    try:
        log = ArrivalLog(host_end)
        client = LinkClient(log, timeout=60.0)
        tris = np.concatenate([ball(40, 0.6, (x, 0, 0)) for x in (-1.2, 0, 1.2)])
        for width, height, lights, reflectance in LOADS:
            driver = Driver(Hal(client), width, height)
            v = 2 * 0.1 * math.tan(math.radians(25))
            driver.camera = Camera(eye=(0, 1, 4), center=(0, 0, 0), near=0.1, view_width=v * width / height,
                                   view_height=v)
            driver.set_material(1, Material(diffuse=(0.9, 0.3, 0.2), specular=(1, 1, 1), specular_level=1,
                                            shininess=30, reflectance=reflectance))
            driver.lights = [Light(type=POINT, position=(3 * math.cos(k), 3, 3 * math.sin(k)),
                                   ambient=(0.05,) * 3, diffuse=(0.2,) * 3) for k in range(lights)]
            driver.set_static(TriangleSet(tris, material=np.ones(len(tris), int)))
            busy = client.stats["busy"]
            log.times.clear()
            t0 = time.monotonic()
            driver.render()
            gaps = np.diff([t0] + log.times)
            assert gaps.max() < MAX_SILENCE, f"no byte from the device for {gaps.max():.2f} s during a " \
                                             f"{driver.times.render:.2f} s render: keepalives starved"
            if driver.times.render >= MIN_RENDER:
                break
        assert driver.times.render >= MIN_RENDER, f"no load renders for {MIN_RENDER} s any more " \
                                                  f"({driver.times.render:.2f} s): add a heavier one to LOADS"
        assert client.stats["busy"] - busy >= int(driver.times.render / 0.2) and client.stats["retries"] == 0
        client.close()
    finally:
        stop.set()
        thread.join(60)

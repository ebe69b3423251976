"""What each transport costs: memory throughput and per-frame overhead against inproc://.

Transports: inproc:// (the device in this process), and three device servers started here
(``python -m rcdevice_sim serve``): a pty opened through pyserial at 3 Mbaud (serial://), TCP
through pyserial's socket:// handler, and pyusb on the virtual USB device (usbsim://).
Measured, in one run:
* memory write and read of ``--mib`` MiB (random bytes, read back and compared), MiB/s;
* frames of an 800x480 Cornell-box-like room (quads cut into a few thousand triangles, a
  tall and a short block, 4 point lights, shadows on) with a small cube that moves every
  frame (so each frame uploads its dynamic part): ms per frame, split into upload (host to
  device), render (CONTROL start to end, as the driver sees it) and readback (framebuffer,
  1.5 MB), and the overhead over inproc; every frame is checked bit-identical to inproc.
The pty is not rate-limited like a real line: a real 3 Mbaud UART moves 0.29 MiB/s, so the
table also gives the line-rate bound of one frame on such a line.

    .venv/bin/python -m bench.links [--mib 16] [--frames 7] [--repeats 3] [--quick]
"""
from __future__ import annotations

import argparse
import math
import os
import select
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np

W, H = 800, 480
UART_BAUD = 3_000_000


def quad(p0, u, v, n: int) -> np.ndarray:
    """A parallelogram p0 + s u + t v cut into 2 n^2 triangles."""
    p0, u, v = (np.asarray(a, np.float64) for a in (p0, u, v))
    s = np.linspace(0, 1, n + 1)
    grid = p0 + s[:, None, None] * u + s[None, :, None] * v
    a, b, c, d = grid[:-1, :-1], grid[1:, :-1], grid[1:, 1:], grid[:-1, 1:]
    return np.concatenate([np.stack([a, b, c], -2).reshape(-1, 3, 3),
                           np.stack([a, c, d], -2).reshape(-1, 3, 3)]).astype(np.float32)


def block(centre, size, angle: float, n: int) -> np.ndarray:
    """The five visible faces of a box rotated ``angle`` radians about y, each n x n quads."""
    cx, cy, cz = centre
    sx, sy, sz = size
    c, s = math.cos(angle), math.sin(angle)
    ex, ez = np.array([c, 0, -s]) * sx, np.array([s, 0, c]) * sz
    ey = np.array([0, sy, 0])
    o = np.array([cx, cy, cz]) - (ex + ey + ez) / 2
    faces = [quad(o + ey, ex, ez, n), quad(o, ex, ey, n), quad(o + ez, ey, ex, n),
             quad(o, ey, ez, n), quad(o + ex, ez, ey, n)]
    return np.concatenate(faces)


def cornell_scene(driver, n: int = 14) -> int:
    """The room, two blocks, four lights; returns the static triangle count."""
    from rcddk.scene import Camera, Light, Material, TriangleSet
    near = 0.1
    view_h = 2 * near * math.tan(math.radians(20))
    driver.camera = Camera(eye=(0, 1, 3.6), center=(0, 1, 0), up=(0, 1, 0), near=near,
                           view_width=view_h * W / H, view_height=view_h)
    driver.options.shadow = True
    for name, diffuse in ((1, (0.75, 0.75, 0.75)), (2, (0.75, 0.15, 0.15)), (3, (0.15, 0.6, 0.15)),
                          (4, (0.8, 0.8, 0.6)), (5, (0.2, 0.3, 0.9))):
        driver.set_material(name, Material(ambient=tuple(0.15 * c for c in diffuse), diffuse=diffuse))
    driver.lights = [Light(position=(x, 1.9, z), ambient=(0.05, 0.05, 0.05), diffuse=(0.3, 0.3, 0.28))
                     for x in (-0.4, 0.4) for z in (-0.4, 0.4)]
    parts = [  # (triangles, material)
        (quad((-1, 0, -1), (0, 0, 2), (2, 0, 0), n), 1),   # floor
        (quad((-1, 2, -1), (2, 0, 0), (0, 0, 2), n), 1),   # ceiling
        (quad((-1, 0, -1), (2, 0, 0), (0, 2, 0), n), 1),   # back wall
        (quad((-1, 0, -1), (0, 2, 0), (0, 0, 2), n), 2),   # left wall, red
        (quad((1, 0, -1), (0, 0, 2), (0, 2, 0), n), 3),    # right wall, green
        (block((-0.35, 0.6, -0.3), (0.55, 1.2, 0.55), 0.3, n // 2), 4),
        (block((0.4, 0.3, 0.3), (0.55, 0.6, 0.55), -0.3, n // 2), 4),
    ]
    tris = np.concatenate([p for p, _ in parts])
    mats = np.concatenate([np.full(len(p), m) for p, m in parts])
    driver.set_static(TriangleSet(tris, material=mats))
    return len(tris)


def moving_cube(frame: int):
    from rcddk.scene import TriangleSet
    tris = block((-0.6 + 0.12 * frame, 1.4, 0.5), (0.2, 0.2, 0.2), 0.2 * frame, 1)
    return TriangleSet(tris, material=np.full(len(tris), 5))


class Server:
    def __init__(self, *args: str) -> None:
        self.proc = subprocess.Popen([sys.executable, "-m", "rcdevice_sim", "serve", "--quiet", *args],
                                     stdout=subprocess.PIPE, text=True)
        ready, _, _ = select.select([self.proc.stdout], [], [], 120)
        self.url = self.proc.stdout.readline().strip() if ready else ""
        if not self.url:
            self.stop()
            raise SystemExit(f"server {args} printed no URL")

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(30)
            except subprocess.TimeoutExpired:
                self.proc.kill()


def throughput(hal, mib: int, repeats: int) -> tuple[float, float]:
    """Best of ``repeats`` write and read rates of ``mib`` MiB, MiB/s (bandwidth: the best run
    is the one least disturbed by other work on the machine)."""
    data = np.random.default_rng(1).integers(0, 256, mib << 20, dtype=np.uint8)
    addr = 64 << 20
    wr = rd = 0.0
    for _ in range(repeats):
        t0 = time.perf_counter()
        hal.write_mem(addr, data)
        t1 = time.perf_counter()
        back = hal.read_mem(addr, data.size)
        t2 = time.perf_counter()
        if not np.array_equal(back, data):
            raise SystemExit("memory read back differs")
        wr, rd = max(wr, mib / (t1 - t0)), max(rd, mib / (t2 - t1))
    return wr, rd


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--mib", type=int, default=16)
    ap.add_argument("--frames", type=int, default=7)
    ap.add_argument("--repeats", type=int, default=3, help="throughput runs per transport (best kept)")
    ap.add_argument("--quick", action="store_true", help="4 MiB once, 2 frames")
    args = ap.parse_args()
    if args.quick:
        args.mib, args.frames, args.repeats = 4, 2, 1
    from rcddk.driver import Driver
    from rchal import open_hal

    tmp = tempfile.mkdtemp(prefix="rc-bench-links-")
    servers = {}
    hals = {}
    try:
        servers["serial (pty)"] = Server("--pty")
        servers["socket (TCP)"] = Server("--tcp", "127.0.0.1:0")
        servers["usbsim (pyusb)"] = Server("--usbsim", os.path.join(tmp, "rc.sock"))
        urls = {"inproc": "inproc://", **{k: s.url for k, s in servers.items()}}
        hals = {name: open_hal(url) for name, url in urls.items()}
        rates = {name: throughput(hal, args.mib, args.repeats) for name, hal in hals.items()}
        drivers = {}
        for name, hal in hals.items():
            drivers[name] = Driver(hal, W, H)
            n_tris = cornell_scene(drivers[name])
            drivers[name].render(moving_cube(0))  # warm: static upload, caches, first-frame compile
        # frames interleaved across transports, so that load from elsewhere hits all alike
        times = {name: [] for name in hals}
        images = {name: [] for name in hals}
        for f in range(1, args.frames + 1):
            for name, d in drivers.items():
                t0 = time.perf_counter()
                images[name].append(d.render(moving_cube(f)))
                times[name].append((time.perf_counter() - t0, d.times.upload, d.times.render,
                                    d.times.readback))
        ms = {name: np.median(np.array(t), axis=0) * 1000 for name, t in times.items()}
        base = ms["inproc"]
        fb_bytes = 4 * W * H
        print(f"\nbench.links: {args.mib} MiB memory write/read (best of {args.repeats}); "
              f"{args.frames} frames {W}x{H} of a Cornell-box room ({n_tris} static triangles, a moving "
              f"10-triangle block, 4 lights, shadows), interleaved across transports, median ms per frame\n")
        head = (f"{'transport':<16} {'payload':>7} {'write MiB/s':>11} {'read MiB/s':>10} {'frame':>7} "
                f"{'upload':>7} {'render':>7} {'readback':>8} {'overhead':>8} {'x inproc':>8} {'same':>5}")
        print(head)
        print("-" * len(head))
        for name in hals:
            total, up, ren, rb = ms[name]
            over = total - base[0]
            payload = getattr(hals[name].transport, "payload", None)
            same = all(np.array_equal(a, b) for a, b in zip(images[name], images["inproc"], strict=True))
            print(f"{name:<16} {payload or '-':>7} {rates[name][0]:>11.1f} {rates[name][1]:>10.1f} "
                  f"{total:>7.1f} {up:>7.1f} {ren:>7.1f} {rb:>8.1f} {over:>8.1f} {total / base[0]:>8.2f} "
                  f"{'yes' if same else 'NO':>5}")
        line = UART_BAUD / 10 / (1 << 20)
        print(f"\noverhead: median frame time minus inproc's; render: CONTROL start to end as the host "
              f"sees it (the device's work plus the link's round trips).\n"
              f"A real {UART_BAUD // 1_000_000} Mbaud UART moves {line:.2f} MiB/s: one {W}x{H} framebuffer "
              f"({fb_bytes / (1 << 20):.2f} MiB) alone takes {fb_bytes / (UART_BAUD / 10):.1f} s on it.")
    finally:
        for hal in hals.values():
            hal.close()
        for s in servers.values():
            s.stop()
        try:
            os.rmdir(tmp)
        except OSError:
            pass


if __name__ == "__main__":
    main()

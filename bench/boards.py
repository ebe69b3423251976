"""Several boards behind one context (HARDWARE.md 8): speed-up, overhead, bytes and split.

Scenes, each at 800x480:
* the Cornell box of examples/guide_9_4_cornell_box.py through its framework class (a frame
  is on_draw, rcFinish and rcReadPixels; the short block moves, so every frame broadcasts its
  tree and records);
* bench/trace.py's sphere of about 100k triangles with 4 shadowing lights, driver level (a
  frame is Driver.render).
Device lists (a table row each), against one in-process board of 1 thread:
* 1 board of 2 threads (the peer the target names: 2 boards within 10 % of it);
* 2 and 4 in-process boards of 1 thread each;
* 2 device servers over socket:// (``serve --threads 1``), started by this script;
* 2 Dask workers of 1 thread each (``dask://local?workers=2&threads=1``, a LocalCluster on
  127.0.0.1 started for each scene), when Dask's distributed is installed (``rcsdk[cluster]``);
* any ``--device LABEL=URLS`` (a comma-separated list, e.g. a Dask pool's
  ``dask://local?workers=2&threads=1``), after those: the hook for other device lists.
Columns: the median frame of the last frames (the split has settled by then), its speed-up
over one board of 1 thread (the median of the rounds' ratios and their range, then the ratio
of the two rows' fastest settled frames: on this shared machine a frame's time moves by
a third for seconds at a time (bench/cores.py --drift), and the fastest frame is the one
such a spell touched least, the reading timeit's documentation recommends), the host's
per-frame overhead (the frame less its longest card's CONTROL-to-readback time), the
longest read of a band after its card's frame (the driver's ``times.readback``), the bytes
written to the boards per frame (memory through the HAL, summed over the boards, plus
register words with several boards), the bytes read back, and the blocks per card after
rebalancing.
Then the unequal boards (clock_mhz 84 against 42, threads 2 against 1) on the sphere: each
frame's split and time from the first split on.

    .venv/bin/python -m bench.boards [--frames 12] [--rounds 3] [--device LABEL=URLS]

Threads of a device: ``?threads=N`` (numba's per calling thread); ``threads`` or
``clock_mhz`` make a model report its measured frame time as tick_count (rcdevice_sim/
boardclock.py), which the rebalance follows. The machine is shared: the load average is
printed with each table, and with each round what a second thread gives a compute-bound
numba loop at that moment (bench/cores.py); ratios within one run are what count, and
``--rounds`` repeats the device lists in rotated orders so that a ratio is the median of
several.
"""
from __future__ import annotations

import argparse
import importlib.util
import math
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from bench.cores import scaling
from bench.trace import H, W, sphere

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ONE = "inproc://?threads=1"


@dataclass
class Row:
    """One device list's frames on one scene."""

    label: str
    frame: list[float] = field(default_factory=list)
    longest_card: list[float] = field(default_factory=list)
    sent: list[int] = field(default_factory=list)
    read: list[int] = field(default_factory=list)
    blocks: list[list[int]] = field(default_factory=list)
    band_read: list[float] = field(default_factory=list)
    rounds: list[float] = field(default_factory=list)
    """The median frame of each round (run_rows)."""

    def add_round(self, part: "Row") -> None:
        """Append one round's (settled) frames and its median frame."""
        for name in ("frame", "longest_card", "sent", "read", "blocks", "band_read"):
            getattr(self, name).extend(getattr(part, name))
        self.rounds.append(statistics.median(part.frame))

    def settled(self, n: int) -> "Row":
        """The last ``n`` frames."""
        return Row(self.label, self.frame[-n:], self.longest_card[-n:], self.sent[-n:], self.read[-n:],
                   self.blocks[-n:], self.band_read[-n:])


class Meter:
    """Per-frame figures of a driver: memory bytes through its HAL, and with several boards
    the register words, the per-card times and the split (rcddk BoardFigures)."""

    def __init__(self, driver) -> None:
        self.driver = driver
        self.mem = 0
        driver.hal.mem_write_observers.append(lambda addr, n: self._add(n))

    def _add(self, n: int) -> None:
        self.mem += n

    def frame(self, row: Row, seconds: float) -> None:
        d, f = self.driver, self.driver.board_figures
        sw, sh = d.surface
        if f is None:  # one board: memory through the HAL, the whole surface read back
            row.sent.append(self.mem)
            row.read.append(4 * sw * sh)
            row.longest_card.append(d.times.render + d.times.readback)
            row.blocks.append([sh >> 4])
        else:
            row.sent.append(f.bytes_broadcast * len(f.cards) + f.control_bytes)
            row.read.append(f.readback_bytes)
            row.longest_card.append(max(c.seconds for c in f.cards))
            row.blocks.append([c.blocks for c in f.cards])
        row.band_read.append(d.times.readback)
        row.frame.append(seconds)
        self.mem = 0


def cornell(urls: str, frames: int, row: Row) -> None:
    from examples.guide_9_4_cornell_box import Tutorial
    app = Tutorial()
    meter: list[Meter] = []

    def progress(f) -> None:
        if not meter:
            meter.append(Meter(app.context.driver))
            return  # the first frame: what the meter did not see
        meter[0].frame(row, f.total)

    app.run(frames=frames + 1, out_dir=None, keep_images=False, device=urls, progress=progress,
            compile_line=False)


def sphere_frames(urls: str, frames: int, row: Row, tris=None) -> None:
    from rchal import open_hals
    from rcddk.driver import Driver
    from rcddk.scene import Camera, Light, Material, TriangleSet
    hals = open_hals(urls)
    d = Driver(hals, W, H)
    try:
        near = 0.1
        vh = 2 * near * math.tan(math.radians(30))
        d.camera = Camera((0, 0, 2.6), (0, 0, 0), (0, 1, 0), near, vh * W / H, vh)
        d.options.shadow = True
        d.options.ray_bounce = 0
        d.set_material(0, Material((0.2, 0.2, 0.2), (0.8, 0.8, 0.8), (0, 0, 0)))
        d.lights = [Light(position=(3 * math.cos(k), 2.0, 3 * math.sin(k) + 1), ambient=(0.05,) * 3,
                          diffuse=(0.3, 0.3, 0.3)) for k in range(4)]
        d.set_static(TriangleSet(sphere() if tris is None else tris))
        d.render()
        meter = Meter(d)
        for _ in range(frames):
            t = time.perf_counter()
            d.render()
            meter.frame(row, time.perf_counter() - t)
    finally:
        d.close()


class Servers:
    """``n`` device servers on loopback TCP, each ``serve --threads 1``; ``urls`` their list."""

    def __init__(self, n: int, *args: str) -> None:
        self.procs = []
        urls = []
        for _ in range(n):
            p = subprocess.Popen([sys.executable, "-m", "rcdevice_sim", "serve", "--tcp", "127.0.0.1:0",
                                  "--quiet", *args], cwd=ROOT, stdout=subprocess.PIPE, text=True)
            self.procs.append(p)
            line = p.stdout.readline().strip() if p.stdout else ""
            if not line:
                self.close()
                raise RuntimeError("a device server printed no URL")
            urls.append(f"{line}?timeout=120")
        self.urls = ",".join(urls)

    def close(self) -> None:
        for p in self.procs:
            p.terminate()
        for p in self.procs:
            p.wait(15)


def device_lists(extra: list[str]) -> list[tuple[str, str | Callable[[], Servers]]]:
    """(label, URLs or a function starting the servers that serve them) of every row."""
    rows: list[tuple[str, str | Callable[[], Servers]]] = [
        ("1 board, 1 thread", ONE),
        ("1 board, 2 threads", "inproc://?threads=2"),
        ("2 boards, 1 thread each", ",".join([ONE] * 2)),
        ("4 boards, 1 thread each", ",".join([ONE] * 4)),
        ("2 servers (socket://), 1 thread each", lambda: Servers(2, "--threads", "1")),
    ]
    if importlib.util.find_spec("distributed") is not None:
        rows.append(("2 Dask workers (dask://local), 1 thread each", "dask://local?workers=2&threads=1"))
    else:
        print("no Dask row: Dask's distributed is not installed (pip install 'rcsdk[cluster]')", file=sys.stderr)
    for item in extra:
        label, sep, urls = item.partition("=")
        if not sep or not urls:
            raise SystemExit(f"--device {item!r}: expected LABEL=URLS")
        rows.append((label, urls))
    return rows


def run_rows(scene: Callable[[str, int, Row], None], rows, frames: int, settle: int,
             rounds: int = 1) -> list[Row]:
    """Each device list's settled frames over ``rounds`` rounds; round k runs the lists from
    the k-th on (rotated), so a slow spell of the machine does not always meet the same list.
    A returned row holds the settled frames of every round and each round's median."""
    out = {label: Row(label) for label, _ in rows}
    for k in range(rounds):
        print(f"  round {k + 1}: a compute-bound numba loop gains {scaling():.2f}x from a second thread "
              f"(bench/cores.py)", file=sys.stderr)
        for label, urls in rows[k % len(rows):] + rows[:k % len(rows)]:
            part = Row(label)
            servers = None
            try:
                if callable(urls):
                    servers = urls()
                    urls = servers.urls
                scene(urls, frames, part)
            finally:
                if servers is not None:
                    servers.close()
            out[label].add_round(part.settled(settle))
            print(f"  round {k + 1}, {label}: {out[label].rounds[-1] * 1e3:.0f} ms", file=sys.stderr)
    return list(out.values())


def load() -> str:
    return "load average " + " ".join(f"{x:.2f}" for x in os.getloadavg())


def table(title: str, rows: list[Row]) -> str:
    """The rows of run_rows: the median frame over every round's settled frames, the
    speed-up as the median (and range) of each round's ratio to the first row's, and the ratio
    of the first row's fastest settled frame to this row's."""
    ref = rows[0].rounds
    lines = [f"### {title} ({load()})", "",
             "| devices | frame (ms) | speed-up | speed-up range | fastest frames | overhead (ms) | "
             "band read (ms) | sent / frame | read back / frame | blocks per card |",
             "|---|---:|---:|---|---:|---:|---:|---:|---:|---|"]
    for r in rows:
        frame = statistics.median(r.frame)
        ratios = [b / f for b, f in zip(ref, r.rounds)]
        spread = f"{min(ratios):.2f}-{max(ratios):.2f}x" if len(ratios) > 1 else "-"
        overhead = statistics.median(f - c for f, c in zip(r.frame, r.longest_card))
        lines.append(f"| {r.label} | {frame * 1e3:.0f} | {statistics.median(ratios):.2f}x | {spread} | "
                     f"{min(rows[0].frame) / min(r.frame):.2f}x | {overhead * 1e3:.1f} | "
                     f"{statistics.median(r.band_read) * 1e3:.1f} | "
                     f"{_bytes(statistics.median(r.sent))} | {_bytes(statistics.median(r.read))} | "
                     f"{'/'.join(map(str, r.blocks[-1]))} |")
    return "\n".join(lines)


def _bytes(n: float) -> str:
    return f"{n / 1e6:.2f} MB" if n >= 1e5 else f"{n / 1e3:.1f} kB"


def unequal(frames: int) -> str:
    tris = sphere()
    lists = [("clock 84 / 42 MHz, 1 thread each", "inproc://?threads=1&clock_mhz=84,inproc://?threads=1&clock_mhz=42"),
             ("threads 2 / 1", "inproc://?threads=2,inproc://?threads=1")]
    lines = [f"### Unequal boards, the sphere ({load()})", "",
             "| frame | " + " | ".join(f"{label}: blocks | ms" for label, _ in lists) + " |",
             "|---:|" + "---|---:|" * len(lists)]
    rows = []
    for label, urls in lists:
        row = Row(label)
        sphere_frames(urls, frames, row, tris)
        rows.append(row)
    for i in range(frames):
        cells = " | ".join(f"{'/'.join(map(str, r.blocks[i]))} | {r.frame[i] * 1e3:.0f}" for r in rows)
        lines.append(f"| {i + 1} | {cells} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(prog="python -m bench.boards", description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=12, help="frames per device list (default 12)")
    p.add_argument("--settle", type=int, default=5, help="the last frames the figures are taken from")
    p.add_argument("--device", action="append", default=[], metavar="LABEL=URLS",
                   help="one more device list (a row), e.g. '2 Dask workers=dask://local?workers=2&threads=1'")
    p.add_argument("--skip-unequal", action="store_true", help="leave out the unequal boards' table")
    p.add_argument("--rounds", type=int, default=1,
                   help="rounds over the device lists, each in a rotated order (default 1); the "
                        "speed-up is the median of the rounds' ratios, with their range")
    args = p.parse_args(argv)
    rows = device_lists(args.device)
    what = f"{args.frames} frames, the last {args.settle} of each in {args.rounds} round(s)"
    print(f"Cornell box (guide_9_4), {W}x{H}", file=sys.stderr)
    cornell_rows = run_rows(cornell, rows, args.frames, args.settle, args.rounds)
    print(table(f"Cornell box (guide_9_4), {W}x{H}, {what}", cornell_rows) + "\n")
    print(f"sphere, {W}x{H}", file=sys.stderr)
    tris = sphere()
    sphere_rows = run_rows(lambda urls, n, row: sphere_frames(urls, n, row, tris), rows, args.frames,
                           args.settle, args.rounds)
    print(table(f"Sphere of {len(tris)} triangles, 4 lights with shadows, {W}x{H}, {what}",
                sphere_rows) + "\n")
    if not args.skip_unequal:
        print(unequal(args.frames) + "\n")


if __name__ == "__main__":
    main()

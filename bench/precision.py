"""Speed against accuracy of the precision variants f24x, f24, f32 and f64, in one run.

For every guide example (examples.EXAMPLES, RCFramework programs; modules that are missing or
fail are listed and skipped) and two stress scenes made at the driver level -- ``mesh100k``
(a sphere of about 100k triangles over a floor, one shadowing light) and ``far1e4`` (a
lit scene of unit-sized objects, camera included, 10^4 units from the origin) -- each
variant renders the same frames on its own device (inproc://?precision=V). Measured:
* ms/frame: the device's time of a frame (the driver's FrameTimes.render: register latch,
  scene cache, kernels, counters), the best of the frames after the first (the first one
  compiles or loads the numba kernels; the best, not the median, because the 2 cores are
  shared with other work);
* the error of the last frame's image against f64 (the reference) and against f24x (the
  hardware's arithmetic): PSNR in dB over the RGB bytes (inf: identical), the largest
  channel difference in 1/255 steps, and the share of pixels with a channel off by more
  than 1/255;
* the time saved by the unit selection: every example once more in f24, its frames
  alternating between the kernel the device chose (SIMX.units_used) and SIMX.force_full
  (the full pipeline), best of each.
Prints the tables (Markdown) and writes out/precision.png, time against PSNR drawn with
matplotlib (the ``bench`` extra; without it the tables come alone); ``--docs`` also puts the
tables into docs/precision.md (between its bench markers) and copies the plot to
docs/precision.png.

    .venv/bin/python -m bench.precision [--size 800x480]
        [--frames 4] [--only NAME ...] [--quick] [--docs]
"""
from __future__ import annotations

import argparse
import math
import os
import shutil
import sys
import time
import traceback
from dataclasses import dataclass, field

import numpy as np

VARIANTS = ("f24x", "f24", "f32", "f64")
REFS = ("f64", "f24x")
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MARK_BEGIN, MARK_END = "<!-- bench:precision begin -->", "<!-- bench:precision end -->"


@dataclass
class Run:
    """One scene in one variant."""

    scene: str
    variant: str
    ms: float = float("nan")
    image: np.ndarray | None = None
    units: int = -1
    error: str | None = None
    frames: list = field(default_factory=list)
    full: list = field(default_factory=list)


# -- error measures ------------------------------------------------------------------------

def psnr(a: np.ndarray, b: np.ndarray) -> float:
    d = a.astype(np.float64) - b.astype(np.float64)
    mse = float(np.mean(d * d))
    return math.inf if mse == 0 else 10 * math.log10(255.0 ** 2 / mse)


def max_diff(a: np.ndarray, b: np.ndarray) -> int:
    return int(np.abs(a.astype(np.int16) - b.astype(np.int16)).max())


def share_off(a: np.ndarray, b: np.ndarray) -> float:
    """Share of pixels with some channel off by more than 1/255."""
    return float((np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=-1) > 1).mean())


# -- the scenes ----------------------------------------------------------------------------

def _best_render(frames) -> float:
    t = [f for f in frames[1:]] or frames
    return 1e3 * float(np.min(t))


def run_example(name: str, variant: str, size, frames: int, alternate: bool = False) -> Run:
    """The example's frames in ``variant``; ``alternate``: odd frames with force_full, and
    ``run.frames`` the chosen-kernel frames, ``run.full`` the full-pipeline ones."""
    from examples import example_class
    base = example_class(name)
    run = Run(name, variant)
    run.full = []

    class Measured(base):
        def on_draw(self):
            if alternate:
                self.context.driver.set_force_full(self.frame_index % 2 == 1)
            return super().on_draw()

        def on_release(self):
            d = self.context.driver
            if alternate:
                d.set_force_full(False)
                d.render()
            run.units = int(d.report().get("units_used", -1))
            return super().on_release()

    Measured.__module__ = base.__module__
    Measured.name = name
    app = Measured(width=size[0], height=size[1])
    log = app.run(frames=frames, out_dir=None, device=f"inproc://?precision={variant}",
                  log=lambda msg: None)
    run.frames = [f.render for f in log.frames]
    if alternate:
        run.full = [1e3 * f.render for f in log.frames[1:] if f.index % 2 == 1]
        run.frames = [f.render for f in log.frames if f.index % 2 == 0]
    run.ms = _best_render(run.frames)
    run.image = log.frames[-1].image
    return run


def sphere(n_target: int, center=(0.0, 0.0, 0.0), radius: float = 1.0) -> np.ndarray:
    n = int(math.sqrt(n_target / 2))
    th = np.linspace(0, np.pi, n + 1)
    ph = np.linspace(0, 2 * np.pi, n + 1)
    t, p = np.meshgrid(th, ph, indexing="ij")
    pts = np.stack([np.sin(t) * np.cos(p), np.cos(t), np.sin(t) * np.sin(p)], -1) * radius
    a, b, c, d = pts[:-1, :-1], pts[1:, :-1], pts[1:, 1:], pts[:-1, 1:]
    tris = np.concatenate([np.stack([a, c, b], 2).reshape(-1, 3, 3),
                           np.stack([a, d, c], 2).reshape(-1, 3, 3)])
    area = np.linalg.norm(np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]), axis=1)
    return (tris[area > 1e-12] + np.asarray(center)).astype(np.float64)


def box(lo, hi) -> np.ndarray:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    c = np.array([[lo[0], lo[1], lo[2]], [hi[0], lo[1], lo[2]], [hi[0], hi[1], lo[2]],
                  [lo[0], hi[1], lo[2]], [lo[0], lo[1], hi[2]], [hi[0], lo[1], hi[2]],
                  [hi[0], hi[1], hi[2]], [lo[0], hi[1], hi[2]]])
    f = [(0, 2, 1), (0, 3, 2), (4, 5, 6), (4, 6, 7), (0, 1, 5), (0, 5, 4), (3, 6, 2), (3, 7, 6),
         (0, 4, 7), (0, 7, 3), (1, 2, 6), (1, 6, 5)]
    return c[np.array(f)]


def quad(center, u, v) -> np.ndarray:
    c, u, v = (np.asarray(a, float) for a in (center, u, v))
    p00, p10, p11, p01 = c - u - v, c + u - v, c + u + v, c - u + v
    return np.array([[p00, p10, p11], [p00, p11, p01]])


def stress_scene(name: str):
    """(triangles, materials per triangle, materials, lights, camera, offset) of a stress scene."""
    from rcddk.scene import Light, Material
    if name == "mesh100k":
        s = sphere(100_000)
        tris = np.concatenate([s, quad((0, -1.0, 0), (4, 0, 0), (0, 0, 4))])
        mats = np.r_[np.full(len(s), 1), [2, 2]]
        materials = {1: Material((0.1, 0.1, 0.12), (0.7, 0.6, 0.5), (1, 1, 1), specular_level=1.0,
                                 shininess=20.0, reflectance=0.25),
                     2: Material((0.1, 0.1, 0.1), (0.5, 0.6, 0.7), (0, 0, 0))}
        eye, center, off = (0.3, 0.8, 3.2), (0, -0.1, 0), np.zeros(3)
    elif name == "far1e4":
        off = np.array([1e4, 1e4, 1e4])
        parts = [sphere(3000, (-0.6, 0, 0), 0.5), box((0.2, -0.5, -0.4), (1.0, 0.3, 0.4)),
                 quad((0, -0.5, 0), (3, 0, 0), (0, 0, 3))]
        tris = np.concatenate(parts) + off
        mats = np.r_[np.full(len(parts[0]), 1), np.full(len(parts[1]), 2), [3, 3]]
        materials = {1: Material((0.1, 0.1, 0.1), (0.8, 0.3, 0.2), (1, 1, 1), specular_level=1.0,
                                 shininess=30.0),
                     2: Material((0.1, 0.1, 0.1), (0.2, 0.6, 0.9), (0, 0, 0), reflectance=0.3),
                     3: Material((0.1, 0.1, 0.1), (0.7, 0.7, 0.6), (0, 0, 0))}
        eye, center = tuple(off + (0.4, 1.0, 2.6)), tuple(off + (0, -0.1, 0))
    else:
        raise KeyError(name)
    light = Light(position=tuple(np.asarray(eye) + (1.5, 2.0, 0.5)), ambient=(0.2, 0.2, 0.2),
                  diffuse=(0.9, 0.9, 0.9), specular=(1, 1, 1))
    return tris.astype(np.float32), mats, materials, [light], (eye, center)


STRESS = ("mesh100k", "far1e4")


def run_stress(name: str, variant: str, size, frames: int, cache: dict) -> Run:
    from rchal import open_hal
    from rcddk.driver import Driver
    from rcddk.scene import Camera, TriangleSet
    if name not in cache:
        cache[name] = stress_scene(name)
    tris, mats, materials, lights, (eye, center) = cache[name]
    w, h = size
    d = Driver(open_hal(f"inproc://?precision={variant}"), w, h)
    near = 0.1
    vh = 2 * near * math.tan(math.radians(25))
    d.camera = Camera(tuple(map(float, eye)), tuple(map(float, center)), (0, 1, 0), near, vh * w / h, vh)
    d.options.ray_bounce = 2
    for k, m in materials.items():
        d.set_material(k, m)
    d.lights = lights
    d.set_static(TriangleSet(tris, material=mats))
    run = Run(name, variant)
    for _ in range(max(2, frames)):
        img = d.render()
        run.frames.append(d.times.render)
    run.ms = _best_render(run.frames)
    run.image = img
    run.units = int(d.report().get("units_used", -1))
    d.hal.close()
    return run


# -- the tables ----------------------------------------------------------------------------

def fmt_psnr(v: float) -> str:
    return "inf" if math.isinf(v) else f"{v:.1f}"


def errors(runs: dict, scene: str, variant: str, ref: str):
    a, b = runs.get((scene, variant)), runs.get((scene, ref))
    if a is None or b is None or a.image is None or b.image is None:
        return None
    return psnr(a.image, b.image), max_diff(a.image, b.image), share_off(a.image, b.image)


def precision_table(runs: dict, scenes: list[str]) -> str:
    head = ("| scene | variant | ms/frame | PSNR vs f64 | max vs f64 | >1/255 vs f64 "
            "| PSNR vs f24x | max vs f24x | >1/255 vs f24x |")
    lines = [head, "|" + "---|" * 9]
    for s in scenes:
        for v in VARIANTS:
            r = runs.get((s, v))
            if r is None:
                continue
            if r.error:
                lines.append(f"| {s} | {v} | failed: {r.error} |  |  |  |  |  |  |")
                continue
            cells = [s, v, f"{r.ms:.1f}"]
            for ref in REFS:
                e = errors(runs, s, v, ref)
                cells += (["-"] * 3 if e is None else
                          [fmt_psnr(e[0]), str(e[1]), f"{100 * e[2]:.2f}%"])
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def summary_table(runs: dict, scenes: list[str]) -> str:
    """Per variant: time relative to f24 (geometric mean) and the worst PSNR vs f64."""
    lines = ["| variant | time / f24 (geo. mean) | worst PSNR vs f64 | worst max vs f64 | scenes |",
             "|---|---|---|---|---|"]
    for v in VARIANTS:
        ratios, worst, worst_max, n = [], math.inf, 0, 0
        for s in scenes:
            r, base = runs.get((s, v)), runs.get((s, "f24"))
            if r is None or r.error or base is None or base.error:
                continue
            n += 1
            ratios.append(r.ms / base.ms)
            e = errors(runs, s, v, "f64")
            if e is not None:
                worst = min(worst, e[0])
                worst_max = max(worst_max, e[1])
        if n:
            g = math.exp(np.mean(np.log(ratios)))
            lines.append(f"| {v} | {g:.2f} | {fmt_psnr(worst)} | {worst_max} | {n} |")
    return "\n".join(lines)


def unit_names(mask: int) -> str:
    from rchal.spec.registers import SIMX_UNITS
    if mask < 0:
        return "?"
    names = [n for bit, n in SIMX_UNITS.items() if mask & bit]
    return "+".join(names) if names else "primary only"


def force_table(runs: dict) -> tuple[str, str]:
    lines = ["| example | units used | ms chosen | ms full pipeline | saved |", "|---|---|---|---|---|"]
    saved_simple = []
    from rchal.spec.registers import UNIT_SECONDARY, UNIT_TEXTURE
    for s, a in runs.items():
        if a.error or not a.full:
            continue
        full = float(np.min(a.full))
        saved = 1 - a.ms / full
        simple = a.units >= 0 and not a.units & (UNIT_SECONDARY | UNIT_TEXTURE)
        if simple:
            saved_simple.append(saved)
        lines.append(f"| {s} | {unit_names(a.units)} | {a.ms:.1f} | {full:.1f} | "
                     f"{100 * saved:.0f}% |")
    note = (f"Simple examples (no secondary rays, no texture): {len(saved_simple)}, mean time saved "
            f"{100 * float(np.mean(saved_simple)):.0f}% against the full pipeline."
            if saved_simple else "No simple example measured.")
    return "\n".join(lines), note


# -- the plot ------------------------------------------------------------------------------

STYLE = {"f24x": ("s", "#c83c28"), "f24": ("o", "#286ec8"), "f32": ("^", "#28a050"),
         "f64": ("D", "#783ca0")}
PSNR_TOP = 100.0


def plot(runs: dict, scenes: list[str], path: str) -> bool:
    """Time (log scale) against PSNR vs f64 per scene and variant; identical images on top.

    matplotlib with the Agg backend (no display needed), from the optional ``bench`` extra;
    False (and a message naming the extra) when it is missing or there is nothing to plot.
    """
    try:
        import matplotlib
    except ImportError:
        print("no plot: matplotlib is missing (pip install 'rcsdk[bench]')", file=sys.stderr)
        return False
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    pts = []
    for s in scenes:
        for v in VARIANTS:
            r = runs.get((s, v))
            e = errors(runs, s, v, "f64")
            if r is None or r.error or e is None or not r.ms > 0:
                continue
            pts.append((s, v, r.ms, min(e[0], PSNR_TOP)))
    if not pts:
        return False
    finite = [p[3] for p in pts if p[3] < PSNR_TOP]
    ymin = max(0.0, math.floor(min(finite + [40.0]) / 10) * 10)
    fig, ax = plt.subplots(figsize=(9, 5.6), dpi=100)
    for v in VARIANTS:
        mine = [p for p in pts if p[1] == v]
        if mine:
            marker, colour = STYLE[v]
            ax.scatter([p[2] for p in mine], [p[3] for p in mine], marker=marker, color=colour,
                       s=36, label=v, zorder=3)
    for s, _, ms, db in pts:
        if s in STRESS and db < PSNR_TOP:
            ax.annotate(s, (ms, db), xytext=(7, 0), textcoords="offset points", va="center",
                        fontsize=8, color="0.35")
    ax.set_xscale("log")
    ax.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda x, _: f"{x:g}"))
    ax.xaxis.set_minor_formatter(matplotlib.ticker.FuncFormatter(  # 2 and 5 of each decade
        lambda x, _: f"{x:g}" if round(x / 10 ** math.floor(math.log10(x))) in (2, 5) else ""))
    ax.set_ylim(ymin, PSNR_TOP + 5)
    ticks = list(range(int(ymin), int(PSNR_TOP) + 1, 10))
    ax.set_yticks(ticks, [("identical" if t == PSNR_TOP else str(t)) for t in ticks])
    ax.grid(True, which="both", color="0.92", zorder=0)
    ax.set_xlabel("device time per frame (ms, log scale)")
    ax.set_ylabel("PSNR against f64 (dB)")
    ax.set_title("Precision variants: speed against accuracy")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False,
              title="one point per scene\nand variant; the\nstress scenes named;\n"
                    "f64 is the reference", title_fontsize=8)
    fig.tight_layout()
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return True


# -- main ----------------------------------------------------------------------------------

def update_docs(text: str, png: str | None) -> None:
    doc = os.path.join(ROOT, "docs", "precision.md")
    s = open(doc).read()
    i, j = s.index(MARK_BEGIN) + len(MARK_BEGIN), s.index(MARK_END)
    open(doc, "w").write(s[:i] + "\n" + text.strip() + "\n" + s[j:])
    if png is not None:
        shutil.copyfile(png, os.path.join(ROOT, "docs", "precision.png"))


def parse_size(text: str) -> tuple[int, int]:
    w, h = (int(v) for v in text.lower().split("x"))
    return w, h


def _progress(items: list) -> tuple:
    """(the items, wrapped in a tqdm bar on stderr when tqdm is installed; a function that
    prints a line above the bar)."""
    try:
        from tqdm import tqdm
    except ImportError:
        return items, lambda line: print(line, file=sys.stderr, flush=True)
    return tqdm(items, desc="runs", unit="run", file=sys.stderr), lambda line: tqdm.write(line, file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=parse_size, default=(800, 480), help="WIDTHxHEIGHT (800x480)")
    ap.add_argument("--frames", type=int, default=4, help="frames per run (the first is not timed)")
    ap.add_argument("--only", nargs="*", default=None, help="scene names to run")
    ap.add_argument("--quick", action="store_true", help="160x96, 3 frames")
    ap.add_argument("--out", default=os.path.join(ROOT, "out"))
    ap.add_argument("--docs", action="store_true", help="update docs/precision.md and .png")
    a = ap.parse_args(argv)
    size, frames = ((160, 96), 3) if a.quick else (a.size, a.frames)
    try:
        from examples import EXAMPLES, example_class
        examples = []
        for name in EXAMPLES:
            try:
                example_class(name)
                examples.append(name)
            except Exception as e:  # an example being written right now
                print(f"skipping example {name}: {e}", file=sys.stderr)
    except ImportError:
        examples = []
    scenes = examples + list(STRESS)
    if a.only:
        scenes = [s for s in scenes if s in a.only]
    runs: dict[tuple[str, str], Run] = {}
    cache: dict = {}
    t0 = time.perf_counter()
    bar, say = _progress([(s, v) for s in scenes for v in VARIANTS])
    for s, v in bar:
        t = time.perf_counter()
        try:
            r = (run_example(s, v, size, frames) if s in examples
                 else run_stress(s, v, size, frames, cache))
        except Exception as e:
            r = Run(s, v, error=f"{type(e).__name__}: {str(e).splitlines()[0][:80]}")
            traceback.print_exc(file=sys.stderr)
        runs[(s, v)] = r
        say(f"  {s:<36} {v:<5} {r.ms:8.1f} ms/frame  ({time.perf_counter() - t:5.1f} s)"
            + (f"  {r.error}" if r.error else ""))
    alternated = {}
    for s in examples:
        if s not in scenes:
            continue
        try:
            alternated[s] = run_example(s, "f24", size, 2 * frames + 1, alternate=True)
        except Exception as e:
            alternated[s] = Run(s, "f24", error=str(e))
        r = alternated[s]
        print(f"  {s:<36} f24 chosen {r.ms:6.1f} / full {min(r.full or [np.nan]):6.1f} ms",
              file=sys.stderr, flush=True)
    ft, note = force_table(alternated)
    png = os.path.join(a.out, "precision.png")
    plotted = plot(runs, scenes, png)
    import numba
    text = "\n\n".join([
        f"Measured by `python -m bench.precision{' --quick' if a.quick else ''}` at "
        f"{size[0]}x{size[1]}, best of {frames - 1} frames after the first, "
        f"{numba.get_num_threads()} numba threads, {time.perf_counter() - t0:.0f} s in all.",
        "Per variant, over all scenes:", summary_table(runs, scenes),
        "Per scene:", precision_table(runs, scenes),
        "Unit selection (f24): the kernel the device chose against SIMX.force_full:", ft, note])
    print(text)
    if plotted:
        print(f"\nplot: {png}")
    if a.docs:
        update_docs(text, png if plotted else None)
        print("docs/precision.md" + (" and docs/precision.png" if plotted else "") + " updated")
    return 0


if __name__ == "__main__":
    sys.exit(main())

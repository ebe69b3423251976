"""Snapshot every guide example's framebuffers and counters, or compare with a snapshot.

    python scripts/snapshot.py save FILE.npz [--size 160x96] [--frames 2] [--variants ...]
    python scripts/snapshot.py compare FILE.npz [--size ...]

A restructuring that must not move a pixel (issue: images, counters and test results stay
bit-identical) is checked by saving a snapshot before it and comparing after it: every
example of ``examples.EXAMPLES`` in every precision variant, each frame's framebuffer
(as ``rcReadPixels`` returns it) and the driver's REPORT and SIMX counters. ``compare``
prints each difference (which example, variant, frame, counter or how many pixels) and
exits 1 when there is any, 0 when everything is bit-identical.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

VARIANTS = ("f24", "f32", "f64", "f24x")


def _size(text: str) -> tuple[int, int]:
    w, h = text.lower().split("x")
    return int(w), int(h)


def render_all(size: tuple[int, int], frames: int, variants: tuple[str, ...]) -> dict[str, np.ndarray]:
    """{'<example>/<variant>/<frame>/image' or '.../counters': array} for every run."""
    from examples import EXAMPLES, example_class

    out: dict[str, np.ndarray] = {}
    w, h = size
    for variant in variants:
        for name in EXAMPLES:
            app = example_class(name)(width=w, height=h)
            reports: list[dict[str, int]] = []
            run = app.run(frames=frames, out_dir=None, device=f"inproc://?precision={variant}",
                          progress=lambda _, a=app, r=reports: r.append(a.context.driver.report()))
            for i, (f, rep) in enumerate(zip(run.frames, reports, strict=True)):
                key = f"{name}/{variant}/{i}"
                out[key + "/image"] = f.image
                names = sorted(rep)
                out[key + "/counter_names"] = np.array(names)
                out[key + "/counters"] = np.array([rep[n] for n in names], dtype=np.int64)
            print(f"{variant} {name}: {len(run.frames)} frames", file=sys.stderr, flush=True)
    return out


def compare(old: dict[str, np.ndarray], new: dict[str, np.ndarray]) -> list[str]:
    """Every difference between two snapshots, as readable lines (empty when identical)."""
    diffs = []
    for key in sorted(set(old) | set(new)):
        if key not in old or key not in new:
            diffs.append(f"{key}: only in the {'new' if key in new else 'old'} snapshot")
            continue
        a, b = old[key], new[key]
        if a.shape != b.shape:
            diffs.append(f"{key}: shape {a.shape} -> {b.shape}")
        elif key.endswith("/image"):
            n = int(np.any(a != b, axis=-1).sum())
            if n:
                diffs.append(f"{key}: {n} pixels differ")
        elif not np.array_equal(a, b):
            if key.endswith("/counters"):
                names = old[key[: -len("counters")] + "counter_names"]
                moved = [f"{n} {int(x)}->{int(y)}" for n, x, y in zip(names, a, b, strict=True) if x != y]
                diffs.append(f"{key}: {', '.join(moved)}")
            else:
                diffs.append(f"{key}: differs")
    return diffs


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("action", choices=("save", "compare"))
    p.add_argument("file")
    p.add_argument("--size", type=_size, default=(160, 96))
    p.add_argument("--frames", type=int, default=2)
    p.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=VARIANTS)
    a = p.parse_args(argv)
    snap = render_all(a.size, a.frames, tuple(a.variants))
    if a.action == "save":
        np.savez_compressed(a.file, **snap)
        print(f"{a.file}: {len(snap)} arrays")
        return 0
    with np.load(a.file) as f:
        old = {k: f[k] for k in f.files}
    diffs = compare(old, snap)
    for d in diffs:
        print(d)
    print("bit-identical" if not diffs else f"{len(diffs)} differences")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())

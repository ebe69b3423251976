"""The ``rcstream`` console script: one subcommand per tool, ``--json`` on each.

Exit codes: 0 ok (streams the same, no findings), 1 differences or findings, 2 usage error
or unreadable input. ``rcstream SUBCOMMAND --help`` describes each.
"""
from __future__ import annotations

import argparse
import json
import sys
from typing import Callable

from rchal.capture import format as fmt
from rchal.capture.reader import StreamError, StreamReader
from rchal.spec.registers import VARIANTS

OK, FOUND, BAD = 0, 1, 2


def _reader(path: str) -> StreamReader:
    return StreamReader(path)


def cmd_info(a) -> int:
    from .info import summary, text
    s = summary(_reader(a.file))
    print(json.dumps(s, indent=1) if a.json else text(s))
    return OK


def cmd_decode(a) -> int:
    from .decode import frames
    from .select import parse
    sel = parse(a.frames)
    what = set(a.what.split(","))
    unknown = what - {"regs", "mem", "records", "api"}
    if unknown:
        raise ValueError(f"--what {a.what!r}: expected a comma-separated subset of regs, mem, records, api")
    reader = _reader(a.file)
    for frame in frames(reader, sel):
        if a.json:
            for item in frame.items:
                print(json.dumps(_item_json(item, sel, "records" in what)))
            continue
        print(f"frame {frame.number}" + ("" if frame.complete else " (no end seen)"))
        for item in frame.items:
            if not _wanted(item, sel, what):
                continue
            print("  " + "\n  ".join(item.lines("records" in what, sel.shows)))
    if reader.stopped:
        print(f"rcstream: {reader.stopped}", file=sys.stderr)
    return OK


def _wanted(item, sel, what) -> bool:
    from .decode import MemItem, RegItem
    if isinstance(item, RegItem):
        return "regs" in what and (not sel.names or any(sel.shows(f.block.name) for f in item.fields))
    if isinstance(item, MemItem):
        return bool({"mem", "records"} & what) and (not sel.names or any(sel.shows(p.name) for p in item.pieces))
    if item.tx.kind == fmt.API_CALL:
        return "api" in what and sel.shows("api")
    return not sel.names


def _item_json(item, sel, records: bool) -> dict:
    from .decode import MemItem, RegItem, piece_lines
    t = item.tx
    d = {"frame": t.frame, "seq": t.seq, "kind": t.name, "addr": t.addr, "n": t.n, "prov": t.label,
         "t_ns": t.t_ns}
    if isinstance(item, RegItem):
        d["fields"] = {f.key: {"raw": f.raw, "value": f.value} for f in item.fields if sel.shows(f.block.name)}
    elif t.kind == fmt.API_CALL:
        d["call"] = t.data.decode()
    elif isinstance(item, MemItem):
        d["pieces"] = [{"region": p.name, "addr": p.addr, "bytes": int(p.data.size),
                        **({"records": piece_lines(p, item.rgba_mode)} if records and sel.shows(p.name) else {})}
                       for p in item.pieces]
    return d


def cmd_export(a) -> int:
    from .jsonl import export
    n = export(_reader(a.file), a.output)
    if a.json:
        print(json.dumps({"records": n, "output": a.output}))
    return OK


def cmd_import(a) -> int:
    from .jsonl import import_
    n = import_(a.file, a.output)
    StreamReader(a.output)
    if a.json:
        print(json.dumps({"records": n, "output": a.output}))
    return OK


def cmd_replay(a) -> int:
    from pathlib import Path
    from .replay import replay
    from .select import parse
    out = Path(a.out) if a.out else None
    if out:
        out.mkdir(parents=True, exist_ok=True)
    found = False
    for res in replay(_reader(a.file), a.device, a.precision, parse(a.frames), timeout=a.timeout):
        png = None
        if out is not None and res.framebuffer is not None:
            png = str(out / f"frame_{res.number:04d}.png")
            save_png(res.framebuffer, png)
        found = found or bool(res.mismatches)
        if a.json:
            print(json.dumps({"frame": res.number, "reads": res.reads, "complete": res.complete,
                              "mismatches": [m.__dict__ for m in res.mismatches], "png": png,
                              "counters": res.counters, "recorded_counters": res.recorded_counters,
                              "seconds": res.seconds, "recorded_seconds": res.recorded_seconds}))
            continue
        print(f"frame {res.number}: {len(res.mismatches)} mismatches in {res.reads} reads; "
              f"{res.seconds:.3f} s (recorded {res.recorded_seconds:.3f} s)" + (f"; {png}" if png else ""))
        for m in res.mismatches:
            print("  " + m.text())
        for k, v in res.counters.items():
            rec = res.recorded_counters.get(k)
            print(f"    {k:<22} {v:>12}   recorded {'-' if rec is None else rec}")
    return FOUND if found else OK


def _diff_replay(a) -> bool:
    """Both streams replayed on ``a.replay``: per frame the PSNR of the two framebuffers and,
    with ``--out``, a PNG of their difference. True when a frame's framebuffers differ."""
    from pathlib import Path

    import numpy as np

    from .bisect import psnr
    from .replay import replay
    from .select import parse
    sel = parse(a.frames)
    out = Path(a.out) if a.out else None
    if out:
        out.mkdir(parents=True, exist_ok=True)
    differ = False
    for ra, rb in zip(replay(_reader(a.a), a.replay, selection=sel), replay(_reader(a.b), a.replay, selection=sel)):
        fa, fb = ra.framebuffer, rb.framebuffer
        if fa is None or fb is None:
            continue
        if fa.shape != fb.shape:
            differ = True
            print(f"frame {ra.number}: framebuffers of {fa.shape[1]}x{fa.shape[0]} and {fb.shape[1]}x{fb.shape[0]}")
            continue
        value = psnr(fa, fb)
        differ = differ or value != float("inf")
        png = None
        if out is not None and value != float("inf"):
            png = str(out / f"diff_{ra.number:04d}.png")
            save_png(np.abs(fa.astype(np.int16) - fb.astype(np.int16)).astype(np.uint8), png)
        line = {"frame": ra.number, "psnr": None if value == float("inf") else value, "png": png}
        print(json.dumps(line) if a.json else f"frame {ra.number}: replayed framebuffers PSNR {value:.2f} dB"
              + (f"; difference {png}" if png else ""))
    return differ


def cmd_diff(a) -> int:
    from .diff import diff
    from .select import parse
    differ = False
    if a.replay:
        differ = _diff_replay(a)
    for fd in diff(_reader(a.a), _reader(a.b), parse(a.frames)):
        differ = differ or not fd.same
        if a.json:
            print(json.dumps({"frame": fd.number, "same": fd.same, "only": fd.only,
                              "summary": fd.summary(),
                              "differences": [{"key": d.key, "group": d.group, "text": d.text(),
                                               "fields": d.fields()} for d in fd.differences]}))
            continue
        if fd.only:
            print(f"frame {fd.number}: only in {fd.only}")
        elif fd.same:
            print(f"frame {fd.number}: same")
        else:
            summary = ", ".join(f"{g} {n}" for g, n in sorted(fd.summary().items()))
            first = fd.differences[0]
            print(f"frame {fd.number}: {len(fd.differences)} differ ({summary})")
            print(f"  first: {first.text()}")
            for line in first.fields():
                print(f"    {line}")
            for d in fd.differences[1:a.limit]:
                print(f"  {d.text()}")
            if len(fd.differences) > a.limit:
                print(f"  ... {len(fd.differences) - a.limit} more (--limit)")
    return FOUND if differ else OK


def cmd_trim(a) -> int:
    from .select import parse
    from .trim import trim
    s = trim(_reader(a.file), parse(a.frames), a.output)
    print(json.dumps(s) if a.json else
          f"{a.output}: frames {', '.join(map(str, s['frames']))} of {a.file} "
          f"after {s['state_bytes']} bytes of memory state")
    return OK


def cmd_check(a) -> int:
    from .check import check
    from .select import parse
    found = 0
    for f in check(_reader(a.file), parse(a.frames)):
        found += 1
        print(json.dumps(f.__dict__) if a.json else f.text())
    if not a.json:
        print(f"{found} findings")
    return FOUND if found else OK


def cmd_stats(a) -> int:
    from .select import parse
    from .stats import stats, text
    rows = stats(_reader(a.file), parse(a.frames), a.baud, a.usb * 1e6)
    print(json.dumps(rows) if a.json else text(rows, a.baud, a.usb * 1e6))
    return OK


def cmd_bisect(a) -> int:
    from .bisect import bisect
    from .select import parse
    if len(a.device) != 2:
        raise ValueError(f"bisect takes two --device URLs, got {len(a.device)}")
    verdicts, first = bisect(_reader(a.file), a.device[0], a.device[1], a.psnr, a.counters,
                             parse(a.frames))
    if a.json:
        print(json.dumps({"first": first, "frames": [{**v.__dict__, "psnr": None if v.psnr == float("inf")
                                                      else v.psnr} for v in verdicts]}))
    else:
        for v in verdicts:
            print(v.text())
        print(f"first frame beyond {a.psnr} dB: {first}" if first is not None
              else f"no frame beyond {a.psnr} dB" + (" or with other counters" if a.counters else ""))
    return FOUND if first is not None else OK


def save_png(rgb, path: str) -> None:
    from PIL import Image
    Image.fromarray(rgb).save(path)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rcstream", description="Command streams of the RayCore 1000 "
                                "SDK: inspect, decode, replay and compare what the driver sends.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def add(name: str, fn: Callable, help: str) -> argparse.ArgumentParser:
        s = sub.add_parser(name, help=help, description=help)
        s.add_argument("--json", action="store_true", help="machine-readable output")
        s.set_defaults(fn=fn)
        return s

    sel_help = ("frames: 3, 2-5, last, 2-5/CONTROL (after the slash: register blocks, memory "
                "regions or api, comma-separated)")
    s = add("info", cmd_info, "version, device INFO, URL, frames, transactions, bytes, duration")
    s.add_argument("file")
    s = add("decode", cmd_decode, "every transaction by register field and memory record")
    s.add_argument("file")
    s.add_argument("--frames", help=sel_help)
    s.add_argument("--what", default="regs,mem,api", help="regs, mem, records, api (comma-separated; "
                   "records lists every memory record's fields, api the rc* calls)")
    s = add("export", cmd_export, "the lossless JSON Lines form")
    s.add_argument("file")
    s.add_argument("-o", "--output", required=True)
    s = add("import", cmd_import, "a stream from its JSON Lines form (the same bytes as the original)")
    s.add_argument("file")
    s.add_argument("-o", "--output", required=True)
    s = add("replay", cmd_replay, "send the stream to a device, compare every recorded read, "
            "write each frame's framebuffer as PNG and its counters beside the recorded ones")
    s.add_argument("file")
    s.add_argument("--device", default="inproc://", help="device URL (default inproc://)")
    s.add_argument("--precision", choices=VARIANTS, help="device-model precision variant")
    s.add_argument("--frames", help=sel_help)
    s.add_argument("--out", help="folder for frame_NNNN.png")
    s.add_argument("--timeout", type=float, default=30.0, help="seconds to wait for a frame's end")
    s = add("diff", cmd_diff, "two streams aligned by frame and by block.field / record type and "
            "index, timing ignored: the first divergence with both values and provenances")
    s.add_argument("a")
    s.add_argument("b")
    s.add_argument("--frames", help=sel_help)
    s.add_argument("--limit", type=int, default=20, help="differences listed per frame (default 20)")
    s.add_argument("--replay", metavar="URL", help="also replay both on this device and compare the "
                   "framebuffers (PSNR)")
    s.add_argument("--out", help="with --replay: folder for diff_NNNN.png (absolute difference)")
    s = add("trim", cmd_trim, "a self-contained stream: the state the selected frames need, "
            "synthesised from the shadow model, then those frames")
    s.add_argument("file")
    s.add_argument("--frames", required=True, help=sel_help)
    s.add_argument("-o", "--output", required=True)
    s = add("check", cmd_check, "static checks: read-only and reserved bits, ranges, registers "
            "never written, unmapped or overlapping memory, records referring out of range, "
            "reads of memory never written")
    s.add_argument("file")
    s.add_argument("--frames", help=sel_help)
    s = add("stats", cmd_stats, "bytes per frame by region and register block, transactions per "
            "frame, the wire time each frame would take on a serial line or USB")
    s.add_argument("file")
    s.add_argument("--frames", help=sel_help)
    s.add_argument("--baud", type=int, default=3_000_000, help="serial baud rate (default 3000000)")
    s.add_argument("--usb", type=float, default=40.0, help="USB rate in MB/s (default 40)")
    s = add("bisect", cmd_bisect, "replay one stream on two devices and report the first frame "
            "whose framebuffers (or counters) diverge beyond the threshold, and where")
    s.add_argument("file")
    s.add_argument("--device", action="append", default=[], required=True,
                   help="a device URL; give two (e.g. inproc://?precision=f24 and ...f64)")
    s.add_argument("--psnr", type=float, default=40.0, help="threshold in dB (default 40)")
    s.add_argument("--counters", action="store_true", help="counters that differ diverge too")
    s.add_argument("--frames", help=sel_help)
    return p


def main(argv: list[str] | None = None) -> int:
    a = parser().parse_args(argv)
    try:
        return a.fn(a)
    except BrokenPipeError:
        return OK
    except (StreamError, ValueError, OSError) as e:
        print(f"rcstream {a.command}: {e}", file=sys.stderr)
        return BAD


if __name__ == "__main__":
    sys.exit(main())

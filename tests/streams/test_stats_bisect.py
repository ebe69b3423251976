"""stats (bytes by region and block, wire time) and bisect (two devices, first divergence)."""
from __future__ import annotations

import json
import math

import numpy as np

from rchal.capture import format as fmt
from rchal.capture.reader import StreamReader, Tx
from rchal.wire.codec import OVERHEAD
from rcstream.bisect import bisect, psnr
from rcstream.cli import main
from rcstream.stats import stats, wire_bytes


def test_stats_adds_up(captured, capsys):
    path, _ = captured
    rows = stats(StreamReader(path))
    assert [r["frame"] for r in rows] == [0, 1, 2]
    for r in rows:
        txs = [t for t in StreamReader(path).records() if t.frame == r["frame"]]
        mem = sum(t.n for t in txs if t.kind == fmt.MEM_WRITE)
        regs = sum(4 * t.n for t in txs if t.kind == fmt.REG_WRITE)
        assert sum(r["written"].values()) == mem + regs
        assert r["read"]["framebuffer"] == 32 * 32 * 4
        assert r["serial_s"] == r["wire_bytes"] * 10 / 3_000_000
    assert main(["stats", "--json", "--frames", "1", str(path)]) == 0
    assert json.loads(capsys.readouterr().out)[0]["frame"] == 1


def test_wire_bytes_by_hand():
    write = Tx(fmt.MEM_WRITE, 0, "", 0, 0, 40000, bytes(40000))
    # 40000 bytes in 3 frames of at most 16384, each acknowledged
    assert wire_bytes(write) == 3 * OVERHEAD + 40000 + 3 * OVERHEAD
    read = Tx(fmt.REG_READ, 0, "", 0, 0, 2, bytes(8))
    assert wire_bytes(read) == OVERHEAD + OVERHEAD + 8


def test_psnr():
    a = np.zeros((4, 4, 3), np.uint8)
    b = a.copy()
    assert psnr(a, b) == math.inf
    b[0, 0, 0] = 255   # mse = 255^2 / 48
    assert math.isclose(psnr(a, b), 10 * math.log10(48))


def test_bisect_same_device_and_variants(captured, capsys):
    path, _ = captured
    verdicts, first = bisect(StreamReader(path), "inproc://", "inproc://", threshold=99.0, counters=True)
    assert first is None and [v.number for v in verdicts] == [0, 1, 2]
    assert all(v.psnr == math.inf and not v.counters for v in verdicts)
    assert main(["bisect", str(path), "--device", "inproc://", "--device", "inproc://"]) == 0
    assert main(["bisect", str(path), "--device", "inproc://"]) == 2

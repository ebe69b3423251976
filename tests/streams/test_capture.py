"""Capture at the HAL: what the stream holds, bad input, and a killed capturing process."""
from __future__ import annotations

import json
import os
import signal
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rchal import Hal, open_transport
from rchal.capture import format as fmt
from rchal.capture.reader import StreamError, StreamReader
from rchal.spec.records import FRAMEBUFFER_PACKING
from rchal.spec.registers import CONFIG, CONTROL, INFO, OPTION

HERE = Path(__file__).parent


def test_frames_markers_and_readback(captured):
    path, images = captured
    r = StreamReader(path)
    assert r.header["info"] == [int(w) for w in INFO.reset_words()]
    assert r.header["url"] == "inproc://" and r.header["revision"] == fmt.map_revision()
    txs = list(r.records())
    assert r.stopped is None
    starts = [t for t in txs if t.kind == fmt.FRAME_START]
    ends = [t for t in txs if t.kind == fmt.FRAME_END]
    assert [t.frame for t in starts] == [0, 1, 2] == [t.addr for t in starts]
    assert [t.frame for t in ends] == [0, 1, 2]
    for k, image in enumerate(images):
        frame = [t for t in txs if t.frame == k]
        control = [t for t in frame if t.kind == fmt.REG_WRITE and t.addr == CONTROL.offset()]
        config = [t for t in frame if t.kind == fmt.REG_WRITE and t.addr == CONFIG.offset()][-1]
        fb = CONFIG.unpack(config.words())["framebuffer_0"]
        c = CONTROL.unpack(control[-1].words())
        assert c["start"] == 1
        reads = [t for t in frame if t.kind == fmt.MEM_READ and t.addr == fb]
        assert len(reads) == 1 and reads[0].n == 4 * c["width"] * c["height"]
        words = np.frombuffer(reads[0].data, np.uint32).reshape(c["height"], c["width"])
        shifts = FRAMEBUFFER_PACKING[0]
        rgb = np.stack([(words >> s) & 0xFF for s in shifts[:3]], -1)[:image.shape[0], :image.shape[1]]
        np.testing.assert_array_equal(rgb, image)
        # the frame's writes come before its start, its read-back after its end
        kinds = [t.kind for t in frame]
        assert kinds.index(fmt.FRAME_START) < kinds.index(fmt.FRAME_END) < kinds.index(fmt.MEM_READ)
    assert all(a.t_ns <= b.t_ns for a, b in zip(txs, txs[1:]))


def test_provenance_labels(captured):
    labels = {t.label for t in StreamReader(captured[0]).records() if t.kind == fmt.REG_WRITE}
    assert "render/_write_registers" in labels and "set_material" in labels
    mem = {t.label for t in StreamReader(captured[0]).records() if t.kind == fmt.MEM_WRITE}
    assert "set_static/_write_encoded" in mem


def test_provenance_of_rc_calls(tmp_path, monkeypatch):
    import rcapi
    path = tmp_path / "api.rcs"
    monkeypatch.setenv("RC_CAPTURE", str(path))
    ctx = rcapi.Context(32, 32)
    monkeypatch.delenv("RC_CAPTURE")
    with ctx:
        ctx.rcClearColor(0.5, 0.5, 0.5, 1.0)
        ctx.rcFinish()
    txs = list(StreamReader(path).records())
    assert "rcFinish/render/_write_registers" in {t.label for t in txs}
    calls = [t.data.decode() for t in txs if t.kind == fmt.API_CALL]
    assert calls == ["rcClearColor(0.5, 0.5, 0.5, 1.0)", "rcFinish()"]


def _bytes(path):
    return Path(path).read_bytes()


def _chunk_offsets(data: bytes) -> list[int]:
    out, pos = [], fmt.PREAMBLE.size
    while pos < len(data):
        out.append(pos)
        _, _, clen, _, _ = fmt.CHUNK.unpack_from(data, pos)
        pos += fmt.CHUNK.size + clen
    return out


def test_truncated_reads_up_to_last_complete_chunk(captured, tmp_path):
    data = _bytes(captured[0])
    offsets = _chunk_offsets(data)
    full = len(list(StreamReader(captured[0]).records()))
    seen = []
    for cut in (offsets[2] + 3, offsets[3] + fmt.CHUNK.size + 5, offsets[-1] + 1, len(data) - 1):
        p = tmp_path / "cut.rcs"
        p.write_bytes(data[:cut])
        r = StreamReader(p)
        n = len(list(r.records()))
        complete = sum(1 for o in offsets if o < cut) - 1
        assert r.stopped is not None and f"byte {cut}" in r.stopped and f"chunk {complete}" in r.stopped
        assert r.chunks_read == complete
        seen.append(n)
    assert seen == sorted(seen) and seen[-1] < full


def test_wrong_version_names_both(captured, tmp_path):
    data = bytearray(_bytes(captured[0]))
    struct.pack_into("<H", data, 8, 7)
    p = tmp_path / "v7.rcs"
    p.write_bytes(bytes(data))
    with pytest.raises(StreamError, match=f"version 7; this reader reads version {fmt.FORMAT_VERSION}"):
        StreamReader(p)


def test_corrupt_chunk_is_named(captured, tmp_path):
    data = bytearray(_bytes(captured[0]))
    off = _chunk_offsets(bytes(data))[2]
    data[off + fmt.CHUNK.size + 4] ^= 0xFF
    p = tmp_path / "bad.rcs"
    p.write_bytes(bytes(data))
    with pytest.raises(StreamError, match=f"chunk 2 at byte {off} is corrupt"):
        list(StreamReader(p).records())


def test_other_register_map_revision_is_refused(captured, tmp_path):
    data = _bytes(captured[0])
    offsets = _chunk_offsets(data)
    r = StreamReader(captured[0])
    header = dict(r.header.values, revision="0123456789ab")
    cctx = fmt.compressor()
    p = tmp_path / "rev.rcs"
    p.write_bytes(data[:fmt.PREAMBLE.size] + fmt.chunk_bytes(0, json.dumps(header).encode(), cctx)
                  + data[offsets[1]:])
    with pytest.raises(StreamError, match=f"revision 0123456789ab; this rchal.spec is revision "
                                          f"{fmt.map_revision()}"):
        StreamReader(p)
    assert StreamReader(p, any_revision=True).header["revision"] == "0123456789ab"


@pytest.mark.parametrize("change, message", [
    ({"mem_size": 1 << 40}, f"mem_size {1 << 40}: expected an integer 1..{fmt.MAX_MEM_SIZE}"),
    ({"mem_size": "256"}, "mem_size '256': expected an integer"),
    ({"info": [1, 2]}, "info \\[1, 2\\]: expected a list of 4 32-bit words"),
    ({"url": None}, "url None: expected a string"),
])
def test_header_values_a_reader_relies_on_are_checked(captured, tmp_path, change, message):
    """A header that declares 1 TiB of memory (found by the stream fuzzer: the shadow model
    allocated it) or lacks what the tools read is refused, naming the value."""
    data = _bytes(captured[0])
    offsets = _chunk_offsets(data)
    header = dict(StreamReader(captured[0]).header.values, **change)
    p = tmp_path / "hdr.rcs"
    p.write_bytes(data[:fmt.PREAMBLE.size] + fmt.chunk_bytes(0, json.dumps(header).encode(),
                                                              fmt.compressor()) + data[offsets[1]:])
    with pytest.raises(StreamError, match=f"chunk 0 \\(the header\\): {message}"):
        StreamReader(p)


@pytest.mark.parametrize("kind, payload, message", [
    (fmt.LABEL, b"\xff\xfe", "label record at offset 0 is not UTF-8"),
    (fmt.API_CALL, b"rcFinish\xff", "api_call record at offset 0 is not UTF-8"),
    (fmt.WAIT, fmt.WAIT_BODY.pack(1, 1, 2.0, 0.5, 7), "wait record at offset 0 has reached 7"),
    (fmt.WAIT, fmt.WAIT_BODY.pack(1, 1, float("nan"), 0.5, 1), "wait record at offset 0 has reached 1, timeout nan"),
])
def test_records_no_recorder_writes_are_corrupt(captured, tmp_path, kind, payload, message):
    """Text that is not UTF-8 and waits that JSON Lines could not carry losslessly (found by the
    stream fuzzer) are named as corrupt records, not raised from the tools that decode them."""
    data = _bytes(captured[0])
    offsets = _chunk_offsets(data)
    record = fmt.RECORD.pack(kind, 0, 0, 0, 0x40, 1 if kind == fmt.WAIT else len(payload)) + payload
    p = tmp_path / "rec.rcs"
    p.write_bytes(data[:offsets[1]] + fmt.chunk_bytes(1, record, fmt.compressor()))
    with pytest.raises(StreamError, match=f"chunk 1 at byte {offsets[1]} is corrupt \\(a {message}"):
        list(StreamReader(p).records())


def test_an_empty_chunk_is_corrupt(captured, tmp_path):
    """The recorder writes no empty chunk, and JSON Lines could not carry one (found by the
    stream fuzzer: the export of such a file did not import)."""
    data = _bytes(captured[0])
    offsets = _chunk_offsets(data)
    p = tmp_path / "empty.rcs"
    p.write_bytes(data[:offsets[1]] + fmt.chunk_bytes(1, b"", fmt.compressor()))
    with pytest.raises(StreamError, match=f"chunk 1 at byte {offsets[1]} is corrupt \\(empty"):
        list(StreamReader(p).records())


def test_not_a_stream(tmp_path):
    p = tmp_path / "x.rcs"
    p.write_bytes(b"hello world, not a stream")
    with pytest.raises(StreamError, match="not a command stream"):
        StreamReader(p)
    with pytest.raises(StreamError, match="cannot open"):
        StreamReader(tmp_path / "missing.rcs")


def test_capture_switches(tmp_path, monkeypatch):
    monkeypatch.setenv("RC_CAPTURE", str(tmp_path / "env.rcs"))
    a, b = Hal(open_transport("inproc://")), Hal(open_transport("inproc://"))
    a.write32(OPTION.offset(), 1)
    a.close(), b.close()
    assert (tmp_path / "env.rcs").exists() and (tmp_path / "env.1.rcs").exists()
    txs = list(StreamReader(tmp_path / "env.rcs").records())
    assert [(t.name, t.addr, list(t.words())) for t in txs] == [("reg_write", OPTION.offset(), [1])]
    monkeypatch.delenv("RC_CAPTURE")
    h = Hal(open_transport("inproc://"), capture=tmp_path / "arg.rcs")
    h.read32(INFO.offset())
    h.close()
    assert [t.name for t in StreamReader(tmp_path / "arg.rcs").records()] == ["reg_read"]


def test_killed_process_leaves_completed_frames_readable(tmp_path):
    path = tmp_path / "killed.rcs"
    env = dict(os.environ, PYTHONPATH=str(HERE.parent.parent))
    proc = subprocess.Popen([sys.executable, str(HERE / "stream_scene.py"), str(path), "--forever"],
                            stdout=subprocess.PIPE, text=True, env=env)
    try:
        done = -1
        for line in proc.stdout:
            done = int(line.split()[1])
            if done >= 3:
                break
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.kill()
        proc.wait(timeout=30)
    assert done >= 3
    r = StreamReader(path)
    txs = list(r.records())
    for k in range(done + 1):
        kinds = [t.kind for t in txs if t.frame == k]
        assert fmt.FRAME_START in kinds and fmt.FRAME_END in kinds and fmt.MEM_READ in kinds, k


def test_capture_url_option(tmp_path):
    from rchal import open_hal
    from rchal.capture.recorder import CaptureTransport
    path = tmp_path / "url.rcs"
    h = open_hal(f"inproc://?precision=f64&capture={path}")
    assert isinstance(h.transport, CaptureTransport) and h.transport.precision == "f64"
    h.write32(OPTION.offset(), 1)
    h.close()
    r = StreamReader(path)
    assert r.header["url"].startswith("inproc://")
    assert [t.name for t in r.records()] == ["reg_write"]


def test_deferred_material_writes_name_the_call_that_changed_the_material(tmp_path):
    """MATERIAL blocks are sent by rcFinish; their label names the rc* call that last changed
    the slot (rcFinish/rcMaterialfv/set_material), and that call is among the api_call
    records the stream holds before the write; material 0 as the context made it is
    ``defaults``. (The driver's reset writes before the first call carry no label.)"""
    from .golden_streams import capture as capture_example
    from rchal.spec.registers import MATERIAL
    path = tmp_path / "cornell.rcs"
    capture_example("guide_9_4_cornell_box", path)
    calls: set[str] = set()
    named = []
    for tx in StreamReader(path).records():
        if tx.kind == fmt.API_CALL:
            calls.add(tx.data.decode().split("(")[0])
        elif tx.kind == fmt.REG_WRITE and MATERIAL.base <= tx.addr < MATERIAL.base + MATERIAL.count * MATERIAL.stride:
            if not calls:
                assert tx.label == "", tx.label
                continue
            parts = tx.label.split("/")
            assert len(parts) == 3 and (parts[0], parts[2]) == ("rcFinish", "set_material"), tx.label
            slot = (tx.addr - MATERIAL.base) // MATERIAL.stride
            assert parts[1] in calls or (parts[1], slot) == ("defaults", 0), f"{tx.label}: not called before"
            named.append(parts[1])
    assert {"rcMaterialfv", "rcColor4f"} <= set(named)

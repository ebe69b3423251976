"""check: a clean capture has no findings; each rule fires on a stream broken for it."""
from __future__ import annotations

import json

import numpy as np

from rchal.capture import format as fmt
from rchal.capture.reader import StreamReader, Tx
from rchal.spec.records import KD_NODE
from rchal.spec.registers import CONFIG, CONTROL, OPTION
from rcstream.check import check
from rcstream.cli import main


def rewrite(src, out, change) -> None:
    """Copy a stream record by record; ``change(tx)`` returns the records to write instead."""
    r = StreamReader(src)
    w = fmt.StreamWriter(out, r.header.raw)
    for tx in r.records(labels=True):
        for t in change(tx):
            w.add(t.kind, t.flags, t.label_id, t.t_ns, t.addr, t.n, t.data)
    w.close()


def rules(path) -> set[str]:
    return {f.rule for f in check(StreamReader(path))}


def test_clean_capture_has_no_findings(captured, capsys):
    assert list(check(StreamReader(captured[0]))) == []
    assert main(["check", str(captured[0])]) == 0


def test_each_rule_fires(captured, tmp_path, capsys):
    src = captured[0]

    def broken(tx: Tx):
        out = [tx]
        if tx.kind == fmt.REG_WRITE and tx.addr == OPTION.offset() and tx.frame == 1:
            w = tx.words().copy()
            f = OPTION.field("ray_bounce")
            w[f.word] = (int(w[f.word]) & ~f.mask) | (15 << f.lsb)
            w[OPTION.field("shadow").word] |= 1 << 12                  # a reserved bit
            tx = Tx(**{**{s: getattr(tx, s) for s in Tx.__slots__}, "data": w.tobytes()})
            out = [tx]
        if tx.kind == fmt.REG_WRITE and tx.addr == CONTROL.offset() and tx.frame == 2:
            junk = np.arange(64, dtype=np.uint8)   # at 255 MiB: no region is there
            out = [Tx(fmt.MEM_WRITE, 0, "", tx.t_ns, 0x0FF0_0000, 64, junk.tobytes(), label_id=0), tx]
        if tx.kind == fmt.MEM_WRITE and tx.label == "set_static/_write_encoded" and tx.frame == 0 \
                and tx.n % 8 == 0 and tx.addr == first_config(src)["node"]:
            nodes = np.frombuffer(tx.data, np.uint32).reshape(-1, 2).copy()
            vals = KD_NODE.unpack(nodes)
            inner = int(np.flatnonzero(vals["axis"] != 3)[0])
            fixed = KD_NODE.pack(len(nodes), number=vals["number"], index=np.where(
                np.arange(len(nodes)) == inner, 999, vals["index"]).astype(np.uint32), axis=vals["axis"])
            out = [Tx(**{**{s: getattr(tx, s) for s in Tx.__slots__}, "data": fixed.tobytes()})]
        return out

    bad = tmp_path / "bad.rcs"
    rewrite(src, bad, broken)
    found = list(check(StreamReader(bad)))
    got = {f.rule for f in found}
    assert {"range", "reserved", "unmapped", "reference"} <= got, [f.text() for f in found]
    assert any("OPTION.ray_bounce = 0xf (15): expected 0..14" in f.message for f in found)
    assert any("right child 999" in f.message for f in found)
    assert main(["check", "--json", str(bad)]) == 1
    assert all(json.loads(line)["rule"] for line in capsys.readouterr().out.splitlines())


def test_frame_with_unwritten_registers(captured, tmp_path):
    bad = tmp_path / "nocfg.rcs"
    rewrite(captured[0], bad, lambda tx: [] if tx.kind == fmt.REG_WRITE and tx.addr == CONFIG.offset() else [tx])
    found = [f for f in check(StreamReader(bad)) if f.rule == "unwritten"]
    assert found and "CONFIG.node never written" in found[0].message


def first_config(path) -> dict:
    for tx in StreamReader(path).records():
        if tx.kind == fmt.REG_WRITE and tx.addr == CONFIG.offset():
            return CONFIG.unpack(tx.words())
    raise AssertionError("no CONFIG write")


def test_a_texture_word_of_a_size_the_device_refuses_describes_no_region():
    """Sizes outside 16..1024 texels (log 4..10) are a bad texture word to the device; the
    shadow once computed a mip chain of -2 levels from log sizes 0 and raised TypeError
    (found by the stream fuzzer). A valid word beside it still gives its texture region."""
    from rcstream.shadow import Shadow
    from rchal.spec.registers import MATERIAL
    shadow = Shadow(1 << 20)
    word = MATERIAL.field("texture_address")

    def texword(log_w, log_h, address, mipmap=1):
        return (1 << 31) | (mipmap << 30) | (log_h << 22) | (log_w << 18) | address

    shadow.write_regs(MATERIAL.offset(0) + word.offset, np.array([texword(0, 1, 1)], np.uint32))
    shadow.write_regs(MATERIAL.offset(1) + word.offset, np.array([texword(4, 5, 2, mipmap=0)], np.uint32))
    textures = [r for r in shadow.regions() if r.name == "texture"]
    assert [(r.base, r.size, r.texture) for r in textures] == [(2 * 0x1000, 4 * 16 * 32, (4, 5, 1))]


def test_a_sparse_region_is_reported_not_decoded(tmp_path):
    """A 300-byte stream that writes one burst at 3 GiB inside a node region starting at 0
    (the header's memory is 4 GiB) once made the reference rule decode 470M nodes (7 GiB);
    the span is now set against the bytes written and the rule skipped, with a finding."""
    import resource
    from rchal.spec.registers import INFO
    header = {"format": 1, "revision": fmt.map_revision(), "url": "inproc://",
              "info": [int(w) for w in INFO.reset_words()], "mem_size": 1 << 32, "level": 1}
    cfg = CONFIG.pack(dict(node=0, primitive=0xF000_0000, list=0xE000_0000, transmit=0xFF00_0000,
                           primitive_info=0xFE00_0000, framebuffer_0=0xFD00_0000))
    body = fmt.RECORD.pack(fmt.REG_WRITE, 0, 0, 0, CONFIG.offset(), cfg.size) + cfg.tobytes()
    for addr in (0xC000_0000, 0xDFFF_FFC0, 0xEFFF_FFC0):
        body += fmt.RECORD.pack(fmt.MEM_WRITE, 0, 0, 0, addr, 64) + b"\x01" * 64
    body += fmt.RECORD.pack(fmt.FRAME_START, 0, 0, 0, 0, 0)
    path = tmp_path / "sparse.rcs"
    cctx = fmt.compressor()
    path.write_bytes(fmt.preamble() + fmt.chunk_bytes(0, json.dumps(header).encode(), cctx)
                     + fmt.chunk_bytes(1, body, cctx))
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    sparse = [f for f in check(StreamReader(path)) if f.rule == "sparse"]
    assert [f.message for f in sparse] == [
        "node records up to 0xe0000000 span 3758096384 bytes of which 128 were written: the "
        "reference rule is skipped for this frame"]
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 256 << 10  # KiB: < 256 MiB more

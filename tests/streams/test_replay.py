"""Replay: a guide example captured on inproc replays on inproc with identical reads and
framebuffers; a changed device answer is reported decoded, and replay goes on."""
from __future__ import annotations

import numpy as np
import pytest

from rchal.capture.reader import StreamReader
from rchal.spec.registers import REPORT
from rcstream.cli import main
from rcstream.replay import Replayer, replay
from rcstream.decode import frame_groups


@pytest.fixture(scope="module")
def cornell(tmp_path_factory):
    """The Cornell box example captured at 64x48 (3 frames) and the images it got."""
    import os
    from examples import example_class
    path = tmp_path_factory.mktemp("cornell") / "cornell.rcs"
    os.environ["RC_CAPTURE"] = str(path)
    try:
        run = example_class("guide_9_4_cornell_box")(width=64, height=48).run(out_dir=None)
    finally:
        del os.environ["RC_CAPTURE"]
    return path, [f.image for f in run.frames]


def test_replay_on_inproc_is_identical(cornell, tmp_path, capsys):
    path, images = cornell
    results = list(replay(StreamReader(path), "inproc://"))
    # the API calls after the last frame (rcReadPixels ...) make a frame without a start
    assert [r.number for r in results] == [0, 1, 2, 3] and not results[3].complete
    for res, image in zip(results, images):
        assert res.complete and res.reads >= 3 and res.mismatches == []
        np.testing.assert_array_equal(res.framebuffer[:image.shape[0], :image.shape[1]], image)
        assert res.recorded_counters == {k: res.counters[k] for k in res.recorded_counters}
        assert res.recorded_counters["ray_count_0"] == 64 * 48
    assert main(["replay", str(path), "--frames", "last", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert main(["replay", str(path), "--frames", "2", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "frame 2: 0 mismatches" in out and (tmp_path / "frame_0002.png").exists()


def test_mismatches_are_all_reported_decoded(captured):
    """A device whose REPORT.tick_count and framebuffer answer differently: every read is
    reported with the field or pixel, and replay reaches the last frame."""
    path, _ = captured
    reader = StreamReader(path)
    rp = Replayer("inproc://", reader.header["mem_size"])
    real_regs, real_mem = rp.transport.read_regs, rp.transport.read_mem

    def regs(addr, count):
        out = np.array(real_regs(addr, count), dtype=np.uint32)
        if addr == REPORT.offset():
            out[0] += 1
        return out

    def mem(addr, nbytes, progress=None):
        out = np.array(real_mem(addr, nbytes), dtype=np.uint8)
        out[4 * 33] ^= 0xFF   # pixel (1, 1) of a 32-wide surface
        return out

    rp.transport.read_regs, rp.transport.read_mem = regs, mem
    results = [rp.frame(txs) for txs in frame_groups(reader)]
    rp.close()
    assert len(results) == 3
    for res in results:
        what = [m.what for m in res.mismatches]
        assert "REPORT.tick_count" in what
        assert any(w.startswith("framebuffer: 1 of 1024 pixels differ, first (1, 1)") for w in what)


def test_precision_variant_is_kept(captured):
    path, _ = captured
    reader = StreamReader(path)
    rp = Replayer("inproc://", reader.header["mem_size"], precision="f64")
    for txs in frame_groups(reader):
        rp.frame(txs)
    from rchal.spec.registers import SIMX, VARIANTS
    word = int(rp.transport.read_regs(SIMX.addr("variant"), 1)[0])
    rp.close()
    assert (word & SIMX.field("variant").mask) >> SIMX.field("variant").lsb == VARIANTS.index("f64")


def test_bisect_finds_the_variants_apart(cornell):
    """f24 and f64 traverse the Cornell box differently: the counters part at frame 0."""
    from rcstream.bisect import bisect
    verdicts, first = bisect(StreamReader(cornell[0]), "inproc://?precision=f24",
                             "inproc://?precision=f64", threshold=0.0, counters=True)
    assert first == 0 and verdicts[0].counters
    assert all(a != b for a, b in verdicts[0].counters.values())

"""The golden streams (golden_streams.py): today's driver sends the same decoded stream, each
golden stream replays on the device to the recorded framebuffers, and in every precision
variant to the golden framebuffers of that variant.

What the driver sends (every write and API call) must be the same to the bit. What the
device answers may move with the floating point of another CPU, so reads are held to the
tolerance of tests/test_golden_examples.py: a replayed framebuffer within 40 dB PSNR of the
recorded one, counters free; every other read the same. The variant goldens are held to
the bit instead: they are the model's own answers (no fastmath, so the only freedom left is
the platform's libm in a few pow/exp/trig calls), and a bit-exact bar is what catches a
one-ulp change of a variant's arithmetic; a failure names the pixels and the PSNR."""
from __future__ import annotations

import numpy as np
import pytest

from .golden_streams import GOLDEN, capture
from rchal.capture import format as fmt
from rchal.capture.reader import StreamReader
from rchal.spec.records import FRAMEBUFFER_PACKING
from rchal.spec.registers import OPTION, VARIANTS
from rcstream.bisect import psnr
from rcstream.decode import frame_groups
from rcstream.diff import diff
from rcstream.replay import Replayer, replay

NAMES = sorted(p.stem for p in GOLDEN.glob("*.rcs"))
MIN_PSNR = 40.0
FREE = ("REPORT.", "SIMX.")
"""Reads whose value follows the rendering: counters."""


def test_every_example_has_a_golden_stream():
    from examples import EXAMPLES
    assert NAMES == sorted(EXAMPLES), "run make golden-streams"


@pytest.mark.parametrize("name", NAMES)
def test_driver_sends_the_golden_stream(name, tmp_path):
    now = tmp_path / f"{name}.rcs"
    capture(name, now)
    for fd in diff(StreamReader(GOLDEN / f"{name}.rcs"), StreamReader(now)):
        assert fd.only is None, f"{name} frame {fd.number} only in {fd.only}"
        sent = [d for d in fd.differences if not d.key.startswith("read ")]
        assert not sent, f"{name} frame {fd.number}: {len(sent)} differ; first: {sent[0].text()}"


@pytest.mark.parametrize("name", NAMES)
def test_golden_stream_replays_to_the_recorded_framebuffers(name):
    reader = StreamReader(GOLDEN / f"{name}.rcs")
    rp = Replayer("inproc://", reader.header["mem_size"])
    complete = 0
    try:
        for txs in frame_groups(reader):
            res = rp.frame(txs)
            complete += res.complete
            other = [m for m in res.mismatches if not m.what.startswith(("framebuffer",) + FREE)]
            assert not other, f"{name}: {other[0].text()}"
            recorded = [t for t in txs if t.kind == fmt.MEM_READ]
            if res.framebuffer is not None and recorded:
                words = np.frombuffer(recorded[-1].data, np.uint32)
                shifts = FRAMEBUFFER_PACKING[rp.shadow.field(OPTION, "rgba_mode")][:3]
                h, w = res.framebuffer.shape[:2]
                rec = np.stack([(words >> s) & 0xFF for s in shifts], -1).astype(np.uint8).reshape(h, -1, 3)[:, :w]
                assert psnr(rec, res.framebuffer) >= MIN_PSNR, f"{name} frame {res.number}"
    finally:
        rp.close()
    assert complete == 3


@pytest.mark.parametrize("precision", VARIANTS)
@pytest.mark.parametrize("name", NAMES)
def test_golden_stream_replays_in_every_variant_to_its_golden_framebuffers(name, precision):
    """Each variant renders each golden stream to the bit of its golden framebuffers
    (golden/NAME.npz, made by ``make golden-streams``): the model is deterministic for one
    variant on one build of the kernels, so any difference is a change of the device model's
    arithmetic (regenerate after an intended one). Reads other than the framebuffer and the
    counters still match the stream recorded at f24."""
    want = np.load(GOLDEN / f"{name}.npz")[precision]
    results = list(replay(StreamReader(GOLDEN / f"{name}.rcs"), "inproc://", precision))
    got = [r for r in results if r.complete]
    assert len(got) == want.shape[0], f"{name} {precision}: {len(got)} complete frames, golden has {want.shape[0]}"
    for res, ref in zip(got, want):
        other = [m for m in res.mismatches if not m.what.startswith(("framebuffer",) + FREE)]
        assert not other, f"{name} {precision}: {other[0].text()}"
        bad = int((res.framebuffer != ref).any(-1).sum())
        assert bad == 0, (f"{name} {precision} frame {res.number}: {bad} of {ref.shape[0] * ref.shape[1]} "
                          f"pixels differ (PSNR {psnr(ref, res.framebuffer):.1f} dB)")


@pytest.mark.parametrize("name", NAMES)
def test_trimmed_golden_replays_like_the_whole(name, tmp_path):
    """``trim --frames 2`` of every golden stream renders frame 2 as the whole stream does."""
    from rcstream.select import parse
    from rcstream.trim import trim
    out = tmp_path / "frame2.rcs"
    trim(StreamReader(GOLDEN / f"{name}.rcs"), parse("2"), out)
    whole = list(replay(StreamReader(GOLDEN / f"{name}.rcs"), "inproc://", selection=parse("2")))
    alone = list(replay(StreamReader(out), "inproc://"))
    assert alone[0].complete
    np.testing.assert_array_equal(alone[0].framebuffer, whole[0].framebuffer)

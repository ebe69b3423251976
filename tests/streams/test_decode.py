"""JSON Lines round trip, info, and decoding by field and record through the shadow model."""
from __future__ import annotations

import json

import numpy as np
import pytest

from . import stream_scene as scene
from rchal.capture.reader import StreamReader
from rchal.spec.numformats import f24_encode
from rchal.spec.records import KD_NODE, TRIANGLE
from rcstream.cli import main
from rcstream.decode import MemItem, frames
from rcstream.regs import fields_of
from rcstream.select import parse
from rchal.spec.registers import OPTION
from rcddk.encode import triangle_records
from rcddk.kdtree import build_kdtree
from rcddk.scene import TriangleSet


def test_export_import_same_bytes(captured, tmp_path, capsys):
    path, _ = captured
    assert main(["export", str(path), "-o", str(tmp_path / "s.jsonl")]) == 0
    lines = (tmp_path / "s.jsonl").read_text().splitlines()
    assert json.loads(lines[0])["type"] == "rcstream-jsonl"
    assert any(json.loads(x).get("kind") == "mem_write" for x in lines[1:])
    assert main(["import", str(tmp_path / "s.jsonl"), "-o", str(tmp_path / "back.rcs")]) == 0
    assert (tmp_path / "back.rcs").read_bytes() == path.read_bytes()


def test_import_rejects_other_files(tmp_path, capsys):
    (tmp_path / "x.jsonl").write_text('{"a": 1}\n')
    assert main(["import", str(tmp_path / "x.jsonl"), "-o", str(tmp_path / "y.rcs")]) == 2
    assert "not an rcstream JSON Lines export" in capsys.readouterr().err


def test_info(captured, capsys):
    assert main(["info", "--json", str(captured[0])]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["frames"] == s["frames_complete"] == 3
    assert s["info"]["magic_code"] == 0x43524153 and s["url"] == "inproc://"
    assert s["by_kind"]["frame_start"] == 3 and s["stopped"] is None


def test_register_fields_by_name():
    words = OPTION.pack({"eye_x": 1.0, "ray_bounce": 3})
    got = {f.key: f for f in fields_of(OPTION.offset(), words)}
    assert got["OPTION.eye_x"].text() == "OPTION.eye_x = 0x3f0000 (1)"
    assert got["OPTION.eye_x"].raw == f24_encode(1.0)
    assert got["OPTION.ray_bounce"].value == 3
    assert len(got) == len(OPTION.fields)


def test_memory_records_through_the_shadow(captured):
    """The decoded static kd tree and triangles are those the driver's encoder makes."""
    path, _ = captured
    tris = TriangleSet(scene.FLOOR, material=1)
    tree = build_kdtree(tris.vertices, 0, 16, 0)
    frame0 = next(frames(StreamReader(path), parse("0")))
    got = {}
    for item in frame0.items:
        if isinstance(item, MemItem) and item.tx.label == "set_static/_write_encoded":
            for p in item.pieces:
                for rec, first, vals in p.records():
                    got[rec.name] = (first, vals)
    first, nodes = got["kd_node"]
    assert first == 0
    want = KD_NODE.unpack(tree.nodes)
    for name in want:
        np.testing.assert_array_equal(nodes[name][:len(tree.nodes)], want[name])
    first, prims = got["triangle"]
    want = TRIANGLE.unpack(triangle_records(tris))
    np.testing.assert_array_equal(prims["bd"][:len(tris)], want["bd"])
    np.testing.assert_array_equal(prims["mat_index"][:len(tris)], [1, 1])
    names = {p.name for it in frame0.items if isinstance(it, MemItem) for p in it.pieces}
    assert {"node", "list", "primitive", "primitive_info", "transmit", "framebuffer"} <= names
    assert "unmapped" not in names


def test_selection_and_filter(captured, capsys):
    sel = parse("1-last/CONFIG")
    assert sel.frames(3) == [1, 2] and sel.shows("CONFIG") and not sel.shows("OPTION")
    assert parse("last").frames(3) == [2]
    with pytest.raises(ValueError, match="expected N, N-M"):
        parse("two")
    assert main(["decode", str(captured[0]), "--frames", "last/CONFIG"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("frame 2") and "CONFIG.framebuffer_0" in out and "OPTION." not in out
    assert main(["decode", str(captured[0]), "--frames", "x-"]) == 2


def test_texture_writes_decode_as_tiles_and_texels_at_their_positions():
    """The driver's tiled upload of a 32x16 mip chain, decoded back: each texel line names the
    level and (x, y) whose RGBA the image holds there, and each 8x8 tile is announced once."""
    import re
    from rcddk.textures import mip_chain, texture_image
    from rcstream.decode import Piece, piece_lines
    from rcstream.shadow import Region
    rng = np.random.default_rng(7)
    levels = mip_chain(rng.integers(0, 256, (16, 32, 4), dtype=np.uint8))
    words, lw, lh = texture_image(levels)
    assert (lw, lh, len(levels)) == (5, 4, 2)
    region = Region("texture", 0x10000, words.nbytes, None, "MATERIAL[1].texture", (lw, lh, len(levels)))
    start = 100  # a write that begins inside tile 1 of level 0 and runs to the end of level 1
    lines = piece_lines(Piece(region, region.base + 4 * start, words[start:].view(np.uint8)))
    texel = re.compile(r"texel L(\d) \((\d+), (\d+)\) word (\d+) = 0x[0-9a-f]{8} "
                       r"\(r (\d+), g (\d+), b (\d+), a (\d+)\)")
    seen = set()
    tiles = [line for line in lines if line.startswith("tile ")]
    for line in lines:
        m = texel.search(line)
        if m is None:
            continue
        lv, x, y, k, *rgba = map(int, m.groups())
        assert tuple(levels[lv][y, x]) == tuple(rgba), line
        seen.add((lv, x, y, k))
    assert len(seen) == words.size - start
    assert {k for *_, k in seen} == set(range(start, words.size))
    assert len(tiles) == 7 + 2  # level 0 (4x2 tiles of 64 words) from tile 1 on, level 1's 2x1
    assert tiles[0].startswith("tile (1, 0) of level 0 (32x16)")
    assert tiles[-1].startswith("tile (1, 0) of level 1 (16x8)")


def test_a_kd_node_with_an_axis_past_leaf_renders_as_not_a_node():
    """The axis field has 3 bits and only 0..3 mean something; 4..7 once raised IndexError in
    the record renderer (found by the stream fuzzer)."""
    from rcstream.decode import Piece, piece_lines
    from rcstream.shadow import Region
    words = KD_NODE.pack(3, axis=np.array([0, 3, 5]), number=np.array([f24_encode(1.5), 2, 7]),
                         index=np.array([4, 9, 1]))
    region = Region("node", 0, 64, KD_NODE, "CONFIG.node")
    lines = piece_lines(Piece(region, 0, words.view(np.uint8)))
    assert lines[0].endswith("(split x at 1.5, right child 4)")
    assert lines[1].endswith("(leaf: 2 primitives from list 9)")
    assert lines[2].endswith("(axis 5: not a node, expected 0..3)")

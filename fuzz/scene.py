"""Fuzz target: the device's scene decoder (rcdevice_sim.scene), which walks whatever a host
left in device memory and registers.

The input fills the CONFIG and AST register blocks (words) and then a 64 KiB device memory;
every register and memory word is the fuzzer's. The decoder must return scene arrays or
raise ``MalformedImage`` with a code of the SIMX error table, nothing else; the arrays it
returns have the tree roots inside the decoded nodes and build the kernels' arrays.
"""
from __future__ import annotations

import numpy as np

from rchal.spec.registers import AST, CONFIG, SIMX_ERRORS
from rcdevice_sim.memory import DeviceMemory
from rcdevice_sim.regfile import RegisterFile
from rcdevice_sim.scene import MalformedImage, SceneDecoder

MEM = 64 << 10
BLOCKS = (CONFIG, AST)
REG_BYTES = 4 * sum(b.dwords for b in BLOCKS)


def _image(data: bytes) -> tuple[DeviceMemory, RegisterFile]:
    regs = RegisterFile()
    raw = data[:REG_BYTES].ljust(REG_BYTES, b"\0")
    words = np.frombuffer(raw, dtype="<u4").astype(np.uint32)
    at = 0
    for block in BLOCKS:
        base = block.offset() // 4
        regs.words[base:base + block.dwords] = words[at:at + block.dwords]
        at += block.dwords
    mem = DeviceMemory(MEM)
    body = np.frombuffer(data[REG_BYTES:REG_BYTES + MEM], dtype=np.uint8)
    mem.data[:body.size] = body
    return mem, regs


def check(data: bytes) -> None:
    mem, regs = _image(data)
    try:
        scene = SceneDecoder(mem).decode(regs)
    except MalformedImage as e:
        assert e.code in SIMX_ERRORS, e.code
        return
    roots = scene.groups[:, 6].astype(np.int64)
    assert ((roots >= 0) & (roots < scene.node_split.size)).all(), roots
    assert ((scene.used_materials >= 0) & (scene.used_materials < 512)).all()
    assert scene.tri_axis.size == scene.tri.shape[0] == scene.info_n.shape[0]
    scene.kernel_tuple(np.float32)  # the arrays the kernels would get can be built

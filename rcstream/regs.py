"""Register words by field, from the register map of ``rchal.spec``.

``REGISTER_WORDS`` maps every register word address to its block, instance and the fields
it holds; ``fields_of(addr, words)`` turns a transaction's words into ``FieldValue`` s and
``FieldValue.text()`` prints them as ``OPTION.eye_x = 0x3F0000 (1.0)``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rchal.spec.numformats import f24_decode
from rchal.spec.registers import BLOCKS, F24, Block, Field


@dataclass(frozen=True, slots=True)
class FieldValue:
    block: Block
    index: int
    field: Field
    raw: int

    @property
    def key(self) -> str:
        """``OPTION.eye_x``, ``MATERIAL[3].diffuse_r``."""
        inst = f"[{self.index}]" if self.block.count > 1 else ""
        return f"{self.block.name}{inst}.{self.field.name}"

    @property
    def value(self) -> float | int:
        return f24_decode(self.raw) if self.field.kind == F24 else self.raw

    def text(self) -> str:
        v = self.value
        shown = f"{v:.7g}" if isinstance(v, float) else str(v)
        return f"{self.key} = {self.raw:#x} ({shown})"


@dataclass(frozen=True, slots=True)
class WordInfo:
    block: Block
    index: int
    fields: tuple[Field, ...]


def _table() -> dict[int, WordInfo]:
    table = {}
    for b in BLOCKS:
        by_word: dict[int, list[Field]] = {}
        for f in b.fields:
            by_word.setdefault(f.word, []).append(f)
        for i in range(b.count):
            for w in range(b.dwords):
                table[b.offset(i) + 4 * w] = WordInfo(b, i, tuple(by_word.get(w, ())))
    return table


REGISTER_WORDS = _table()


def word_info(addr: int) -> WordInfo | None:
    """The block word at byte address ``addr`` (None: no block covers it)."""
    return REGISTER_WORDS.get(addr)


def fields_of(addr: int, words: np.ndarray) -> list[FieldValue]:
    """Every field the words written or read at ``addr`` cover, in address order."""
    out = []
    for k, w in enumerate(words.tolist()):
        info = REGISTER_WORDS.get(addr + 4 * k)
        if info is None:
            continue
        for f in info.fields:
            out.append(FieldValue(info.block, info.index, f, (w & f.mask) >> f.lsb))
    return out


def reserved_bits(addr: int, word: int) -> int:
    """Bits of ``word`` at ``addr`` that no field covers (all of them outside every block)."""
    info = REGISTER_WORDS.get(addr)
    if info is None:
        return word
    used = 0
    for f in info.fields:
        used |= f.mask
    return word & ~used & 0xFFFFFFFF


def block_span(addr: int, count: int) -> str:
    """A short name for the register range: ``OPTION``, ``MATERIAL[3]``, ``SIMX+0x8``."""
    info = REGISTER_WORDS.get(addr)
    if info is None:
        return f"{addr:#07x}"
    inst = f"[{info.index}]" if info.block.count > 1 else ""
    off = addr - info.block.offset(info.index)
    return f"{info.block.name}{inst}" + (f"+{off:#x}" if off or count < info.block.dwords else "")

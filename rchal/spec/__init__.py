"""The datasheet as code: register map, memory records and number formats of the RayCore 1000.

The one place where a register, a field or a memory layout is declared; the HAL, the driver
kit and the device model import it (the device imports nothing else of ours).
"""
from . import numformats, records, registers
from .numformats import (f16_decode, f16_encode, f24_decode, f24_decode_array, f24_encode,
                         f24_encode_array, f24_quantize, f24_quantize_array)
from .records import (GROUP_BOX, KD_NODE, LIST_ENTRY, PRIMITIVE_INFO, RECORDS, TRANSMIT,
                      TRIANGLE, Record, RField)
from .registers import (AST, BLOCKS, CONFIG, CONTROL, INFO, LIGHT, MATERIAL, OPTION, REPORT,
                        SIMX, Block, Field)

__all__ = [
    "numformats", "records", "registers",
    "f16_decode", "f16_encode", "f24_decode", "f24_decode_array", "f24_encode",
    "f24_encode_array", "f24_quantize", "f24_quantize_array",
    "GROUP_BOX", "KD_NODE", "LIST_ENTRY", "PRIMITIVE_INFO", "RECORDS", "TRANSMIT", "TRIANGLE",
    "Record", "RField",
    "AST", "BLOCKS", "CONFIG", "CONTROL", "INFO", "LIGHT", "MATERIAL", "OPTION", "REPORT",
    "SIMX", "Block", "Field",
]

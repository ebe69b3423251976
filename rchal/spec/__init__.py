"""The datasheet as code: register map, memory records and number formats of the RayCore 1000.

The one place where a register, a field or a memory layout is declared; the HAL, the driver
kit and the device model import it (the device imports nothing else of ours).
"""
from . import numformats, records, registers
from .numformats import (f16_decode, f16_encode, f24_decode, f24_decode_array, f24_encode,
                         f24_encode_array, f24_quantize, f24_quantize_array)
from .records import (FRAME_F32, GROUP_BOX, GROUP_BOX_F32, KD_NODE, LIGHT_F32, LIST_ENTRY,
                      MATERIAL_F32, PRIMITIVE_INFO, PRIMITIVE_INFO_F32, RECORDS, TRANSMIT,
                      TRIANGLE, TRIANGLE_F32, Record, RField)
from .registers import (AST, BLOCKS, CONFIG, CONTROL, INFO, LIGHT, MATERIAL, OPTION, REPORT,
                        SIMX, Block, Field)

__all__ = [
    "numformats", "records", "registers",
    "f16_decode", "f16_encode", "f24_decode", "f24_decode_array", "f24_encode",
    "f24_encode_array", "f24_quantize", "f24_quantize_array",
    "GROUP_BOX", "KD_NODE", "LIST_ENTRY", "PRIMITIVE_INFO", "RECORDS", "TRANSMIT", "TRIANGLE",
    "FRAME_F32", "GROUP_BOX_F32", "LIGHT_F32", "MATERIAL_F32", "PRIMITIVE_INFO_F32", "TRIANGLE_F32",
    "Record", "RField",
    "AST", "BLOCKS", "CONFIG", "CONTROL", "INFO", "LIGHT", "MATERIAL", "OPTION", "REPORT",
    "SIMX", "Block", "Field",
]

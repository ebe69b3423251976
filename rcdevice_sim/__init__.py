"""rcdevice_sim: the software RayCore 1000 -- registers, memory and the pipeline units in numba.

It imports nothing of the project but ``rchal.spec`` (the register map and memory formats).
"""
from .device import Device

__all__ = ["Device"]

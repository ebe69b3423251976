"""``make demo``: render the guide's examples through the whole stack on the default device.

Each example writes its PNG under out/ and prints its frame times; the demo adds the
first-frame time (which includes compiling or loading the device's numba kernels).
"""
from __future__ import annotations

import importlib
import time

EXAMPLES = ("examples.guide_translate",)


def main() -> None:
    for name in EXAMPLES:
        t0 = time.perf_counter()
        importlib.import_module(name).main([])
        print(f"{name}: {time.perf_counter() - t0:.2f} s in all")


if __name__ == "__main__":
    main()

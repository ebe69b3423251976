"""``python -m rcdevice_sim serve ...``: the device model as a server process (see
``rcdevice_sim.serve.cli``; ``python -m rcdevice_sim serve --help``).
``python -m rcdevice_sim warmup [--precision f24 f64 ...]``: compile the kernels ahead
(``rcdevice_sim.warmup``)."""
from __future__ import annotations

import sys

COMMANDS = ("serve", "warmup")


def main(argv: list[str]) -> int:
    if not argv or argv[0] not in COMMANDS:
        print(f"usage: python -m rcdevice_sim {{{','.join(COMMANDS)}}} ...  "
              f"(python -m rcdevice_sim {{serve,warmup}} --help)", file=sys.stderr)
        return 2
    if argv[0] == "warmup":
        from .warmup import main as warmup
        return warmup(argv[1:])
    from .serve.cli import main as serve
    return serve(argv[1:])


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

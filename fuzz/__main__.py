"""``python -m fuzz TARGET [--seconds S] [--corpus DIR]``: coverage-guided fuzzing with atheris.

TARGET is a module of this package (``link``, ``scene``, ``stream``). The Python functions of the
target's modules are instrumented for coverage (numba-compiled ones cannot be: numba compiles
from the original bytecode, and their branches are not seen). The kept corpus
tests/corpus/TARGET (the cases ``make test`` replays) seeds the run; new inputs and any
``crash-*`` go to the working corpus (default out/corpus/TARGET). A crash, once fixed, is
copied into tests/corpus/TARGET, and so are the new inputs of a run worth keeping (they are
small). libFuzzer's ``-merge=1`` does not work here: it re-executes argv[0] as a program.
libFuzzer's flags and more seed folders may follow ``--``.
"""
from __future__ import annotations

import argparse
import importlib
import inspect
import os
import sys
from types import ModuleType

INSTRUMENTED = {"link": ("rchal.wire.codec",), "scene": ("rcdevice_sim.scene", "rcdevice_sim.memory"),
                "stream": ("rchal.capture.reader", "rcstream.decode", "rcstream.shadow", "rcstream.check",
                           "rcstream.regs", "rcstream.info", "rcstream.jsonl")}
"""The modules whose coverage guides each target."""


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m fuzz", description=__doc__.splitlines()[0])
    p.add_argument("target", choices=sorted(INSTRUMENTED))
    p.add_argument("--seconds", type=int, default=600, help="total fuzzing time (default 600)")
    p.add_argument("--corpus", help="working corpus folder (default out/corpus/TARGET)")
    args, extra = p.parse_known_args(argv)
    extra = [a for a in extra if a != "--"]  # libFuzzer flags and more seed folders
    try:
        import atheris
    except ImportError:
        print("python -m fuzz: atheris is not installed (pip install -e '.[fuzz]')", file=sys.stderr)
        return 2
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    kept = os.path.join(root, "tests", "corpus", args.target)
    corpus = args.corpus or os.path.join(root, "out", "corpus", args.target)
    os.makedirs(corpus, exist_ok=True)
    seeds = [kept] if os.path.abspath(corpus) != kept else []
    for name in INSTRUMENTED[args.target]:
        _instrument(importlib.import_module(name), atheris.instrument_func)
    target = importlib.import_module(f"fuzz.{args.target}")
    flags = [sys.argv[0], f"-max_total_time={args.seconds}", f"-artifact_prefix={corpus}/",
             "-timeout=20", "-rss_limit_mb=4096", "-print_final_stats=1", corpus, *seeds, *extra]
    atheris.Setup(flags, target.check)
    atheris.Fuzz()
    return 0


def _instrument(module: ModuleType, instrument) -> None:
    """Replace the plain Python functions and methods defined in ``module`` by instrumented ones."""
    for owner in [module] + [c for c in vars(module).values()
                             if inspect.isclass(c) and c.__module__ == module.__name__]:
        for attr, value in list(vars(owner).items()):
            if inspect.isfunction(value) and value.__module__ == module.__name__:
                setattr(owner, attr, instrument(value))


if __name__ == "__main__":
    sys.exit(main())

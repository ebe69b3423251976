"""docs/reference.md is the generator's output, and the declarations it is generated from are
the ones the functions check with: every declared value is accepted, any other refused with
the declared error."""
import inspect
import pathlib

import pytest

from rcapi import Context
from rcapi.accepted import Enums
from rcapi.entry import ACCEPTS, REGISTRY
from rcapi.reference import markdown

ROOT = pathlib.Path(__file__).resolve().parents[2]
NOT_A_CONSTANT = 0x7FF0F
SAMPLES = {"params": [0, 0, 0, 1], "pointer": None, "indices": bytes(12), "count": 3,
           "width": 16, "height": 16, "pixels": None}
"""Valid values of the other parameters, by name (0 where none is given)."""
SETUP = {"rcMatrixIndexPointerOES": ("rcEnable", 0x8840),        # RC_MATRIX_PALETTE_OES
         "rcWeightPointerOES": ("rcEnable", 0x8840),
         "rcGetBufferParameteriv": ("rcBindBuffer", 0x8892, 1)}  # RC_ARRAY_BUFFER
"""The state a function checks before its enum arguments."""


def test_reference_doc_is_current():
    doc = (ROOT / "docs" / "reference.md").read_text()
    assert doc == markdown(), \
        "docs/reference.md is stale: run python -m rcapi.reference > docs/reference.md"


def _cases():
    for name, accepts in sorted(ACCEPTS.items()):
        for param, accepted in accepts.items():
            kinds = accepted.items() if isinstance(accepted, dict) else [(None, accepted)]
            for key, enums in kinds:
                yield pytest.param(name, param, key, enums, id=f"{name}-{param}-{enums.kind}")


def _call(name: str, param: str, key, value: int):
    """``name`` called with ``value`` for ``param``, its other declared enum parameters at
    their first accepted value (``key`` for a parameter whose kind depends on it) and 0 for
    the rest; returns the reason of the error it recorded ("" for none)."""
    fn = REGISTRY[name]
    params = [p for p in inspect.signature(fn.__wrapped__).parameters.values()][1:]
    args = []
    for p in params:
        if p.default is not p.empty:
            break
        declared = ACCEPTS[name].get(p.name)
        if p.name == param:
            args.append(value)
        elif isinstance(declared, Enums):
            args.append(key if key is not None and key in declared else next(iter(declared)))
        else:
            args.append(SAMPLES.get(p.name, 0))
    with Context(16, 16, render=False, error_checking=False) as ctx:
        if name in SETUP:
            getattr(ctx, SETUP[name][0])(*SETUP[name][1:])
        fn(ctx, *args)
        code = ctx.rcGetError()
        return code, ctx.errors.reason if code else ""


@pytest.mark.parametrize("name, param, key, enums", list(_cases()))
def test_declared_values_are_exactly_what_the_function_accepts(name, param, key, enums):
    code, reason = _call(name, param, key, NOT_A_CONSTANT)
    assert code == enums.error and reason.startswith(f"{enums.kind} "), (code, reason)
    for n, v in zip(enums.names, enums):
        code, reason = _call(name, param, key, v)
        assert not reason.startswith(f"{enums.kind} "), f"{n} refused: {reason}"

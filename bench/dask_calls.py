"""What one call to a ``dask://`` board costs: an actor call against a task on pinned state.

``rchal.transports.dask`` keeps each device model in a Dask actor. The alternative is pinned
state: the device kept in the worker process and reached by a task submitted to that worker
(``client.submit(f, workers=[w])``), which goes through the scheduler. Both do the same
work here, a register read of the device (the smallest call a frame makes), on a
LocalCluster of one worker on 127.0.0.1; an actor call carrying 1 MiB of writes (a frame's
upload); and an actor call answering with an 800x480 framebuffer, 1.5 MB (what the call that
starts a frame brings back). Prints milliseconds per call and the ratio.

    .venv/bin/python -m bench.dask_calls [--calls 200]
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np

from rchal.spec.registers import CONTROL
from rchal.transports.dask import DeviceActor

PINNED = "rcsdk_pinned_board"
"""The attribute of the worker object that holds the pinned device (the alternative)."""


def _pin() -> None:
    from distributed import get_worker

    setattr(get_worker(), PINNED, DeviceActor({}))


def _pinned_read() -> object:
    from distributed import get_worker

    return getattr(get_worker(), PINNED).apply([], ("regs", CONTROL.offset(), 1))


def _per_call(call, n: int) -> float:
    """Milliseconds per call of ``n`` calls (after one unmeasured call)."""
    call()
    t0 = time.perf_counter()
    for _ in range(n):
        call()
    return (time.perf_counter() - t0) / n * 1e3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--calls", type=int, default=200)
    args = ap.parse_args()
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0") as cluster, Client(cluster) as client:
        [worker] = client.scheduler_info()["workers"]
        actor = client.submit(DeviceActor, {}, actor=True, workers=[worker]).result()
        client.submit(_pin, workers=[worker], pure=False).result()
        read = ("regs", CONTROL.offset(), 1)
        upload = [("mem", 0, np.zeros(1 << 20, np.uint8))]
        frame = ("mem", 0, 4 * 800 * 480)
        rows = [
            ("actor call (a register read)", _per_call(lambda: actor.apply([], read).result(), args.calls)),
            ("task on pinned state (the same read)",
             _per_call(lambda: client.submit(_pinned_read, workers=[worker], pure=False).result(),
                       args.calls)),
            ("actor call with 1 MiB of writes", _per_call(lambda: actor.apply(upload, read).result(),
                                                          max(1, args.calls // 10))),
            ("actor call answering 1.5 MB (an 800x480 framebuffer)",
             _per_call(lambda: actor.apply([], frame).result(), max(1, args.calls // 10))),
        ]
    load = os.getloadavg()[0]
    print(f"| call (1 worker, 127.0.0.1; load {load:.1f}) | ms per call | against the actor call |")
    print("|---|---|---|")
    for name, ms in rows:
        print(f"| {name} | {ms:.2f} | {ms / rows[0][1]:.1f}x |")


if __name__ == "__main__":
    main()

"""The one driver loop, and the observers that watch it.

:func:`run_loop` steps a :class:`psph.stepping.simulation.Simulation` to its end; everything
else a run does between steps is an observer: the time series (``diagnostics.csv``),
the HDF5 snapshots, the checkpoints, the progress bar, the result files, a sampler of
bounds. An observer has any of these methods, each called on every rank (they may be
collective):

- ``start(sim)``: before the first step (after a restore);
- ``after_step(sim, row)``: after every step, with the step's row (``row["wall_time"]``
  is the loop's wall time so far);
- ``finish(sim)``: after the last step (``sim.loop_time`` is set);
- ``failed(sim, error)``: when the watchdog stops the run, before the error goes on.

An observer with a ``key`` and ``state()`` / ``restore(state)`` is carried through
checkpoints. Observers run in the order given.
"""

from __future__ import annotations

import time

from psph.errors import WatchdogError


def _call(observers, method, *args):
    for observer in observers:
        f = getattr(observer, method, None)
        if f is not None:
            f(*args)


def run_loop(sim, observers=()) -> None:
    """Step ``sim`` from its current step to its last (or until an observer sets
    ``sim.stopped``), calling the observers (collective)."""
    comm = sim.comm
    _call(observers, "start", sim)
    comm.barrier()
    t_loop = time.perf_counter()
    try:
        while sim.step_index < sim.steps and not sim.stopped:
            row = sim.step()
            row["wall_time"] = time.perf_counter() - t_loop
            _call(observers, "after_step", sim, row)
    except WatchdogError as exc:
        sim.loop_time = time.perf_counter() - t_loop
        _call(observers, "failed", sim, exc)
        raise
    comm.barrier()
    sim.loop_time = time.perf_counter() - t_loop
    _call(observers, "finish", sim)

"""The watchdog: a run that goes non-finite or out of physical bounds stops, on every
rank, with the particle and the rates that produced the value.

Its flag travels in the step's one sum (:meth:`psph.stepping.simulation.Simulation.step`), so it
costs no collective of its own; it looks after removal has marked what leaves in the step
(and passed its excess on), before the updates act.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from psph.errors import WatchdogError
from psph.geometry.labels import NAMES, REMOVED


class Watchdog:
    """Every live owned particle's temperature must stay finite, within ``[lo, hi]``.

    Its pass over the particles also gives :attr:`range`, ``(max, min)`` of the live
    owned temperatures at the end of the step, before the updates (removal) act: the
    sheet's report bounds those (:mod:`psph.cases.sheet_report`)."""

    def __init__(self, bounds, label=None):
        self.bounds = bounds  # a [watchdog] section: min_temperature, max_temperature
        self.label = label  # labels (removed particles are not checked); None: all live
        self.leaving = None  # uint8 over the particles: this step's removal takes them (or None)
        self.bad = -1
        self.range = (-np.inf, np.inf)

    def local_figures(self, sim) -> list:
        n = sim.particles.n_owned
        label = self.label if self.label is not None else np.zeros(n, dtype=np.int8)
        leaving = self.leaving if self.leaving is not None else np.zeros(n, dtype=np.uint8)
        self.bad, hi, lo = _scan(sim.temperature(sim.field), label, leaving, n,
                                 self.bounds.min_temperature, self.bounds.max_temperature)
        self.range = (hi, lo)
        return [float(self.bad >= 0)]

    def verdict(self, sim, totals) -> None:
        if totals[0] > 0:  # stop before the updates act on the bad field
            self._fail(sim, self.bad)

    def _fail(self, sim, bad):
        """Name the first bad particle (on the lowest rank that has one) and raise on
        every rank. Collective: every rank re-evaluates the rates at the start of the
        failing step, term by term, so the message can show what produced the value."""
        n = sim.particles.n_owned
        field = sim.field
        failed = field[:n].copy()
        field[:n] = sim.previous
        sim.halo.update(field)
        temperature, conducted = sim.temperature_and_conducted(field)
        if sim.context is not None:  # the sources that read it see the step's start
            sim.context.conducted = conducted
        parts = {"conduction": sim.operator.apply(conducted, np.zeros(n), sim.alpha)}
        for effect in sim.sources:
            parts[effect.name] = np.zeros(n)
            effect.add_rate(temperature, sim.t - sim.dt, parts[effect.name])
        field[:n] = failed
        sim.halo.update(field)
        message = self._describe(sim, bad, parts) if bad >= 0 else None
        messages = [m for m in sim.comm.allgather(message) if m]
        raise WatchdogError(messages[0])

    def _describe(self, sim, i, parts) -> str:
        p = sim.particles
        x = p.positions[i]
        rates = ", ".join(f"{name} {rate[i]:.6g} K/s" for name, rate in parts.items())
        label = "" if self.label is None else f", label {NAMES[int(self.label[i])]}"
        b = self.bounds
        return (
            f"watchdog: step {sim.step_index} (t = {sim.t:.6g} s): particle gid "
            f"{int(p.gid[i])} at ({x[0]:.6g}, {x[1]:.6g}, {x[2]:.6g}) m{label}, has T = "
            f"{float(sim.field[i]):.6g} K (it was {float(sim.previous[i]):.6g} K; bounds "
            f"[{b.min_temperature}, {b.max_temperature}] K); rates at the start of the "
            f"step: {rates}"
        )


@njit(cache=True)
def _scan(field, label, leaving, n, lo, hi):
    """``(index of the first live owned particle whose T is not finite or out of
    bounds, or -1; max and min T of the live owned particles)``; the particles that this
    step's removal takes (``leaving``) count in the range and are judged only finite."""
    bad = -1
    top = -np.inf
    bottom = np.inf
    for i in range(n):
        if label[i] == REMOVED:
            continue
        t = field[i]
        if leaving[i] and abs(t) < np.inf:  # leaving, and finite: not judged
            top = max(top, t)
            bottom = min(bottom, t)
            continue
        if not (t >= lo and t <= hi):  # also catches NaN
            if bad < 0:
                bad = i
            continue
        top = max(top, t)
        bottom = min(bottom, t)
    return bad, top, bottom

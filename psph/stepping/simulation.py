"""The state of a run and one step of it, for every case.

``field`` holds the state variable of the owned particles, then the ghosts' (the
temperature, or with a :class:`psph.physics.effects.base.StateChange` a temperature-equivalent
enthalpy). Between steps the ghosts are current (the set-up, every step's end and a
restore see to it), and the first rate evaluation of a step relies on it: code that
writes ``field[:n_owned]`` from outside on several ranks must call
``halo.update(field)`` before the next :meth:`Simulation.step`.

One step (:meth:`Simulation.step`):

1. the integrator advances the state with ``du/dt = alpha lap(T) + sum of the
   sources`` (:meth:`Simulation.rate`; a halo exchange inside every evaluation but the
   first), then the new state's halo is exchanged;
2. the updates (removal: what leaves, and where its excess goes) and then the checks
   (the watchdog, which passes over what leaves) give their local figures, which go
   over the ranks in one sum; a check may stop the run there, on every rank;
3. the updates act; if any changed particles, the fields they wrote that some effect
   needs in the halo are exchanged, the case's ``relabelled`` hooks run (the sheet
   re-couples the rows next to particles that changed set) and the sources refresh
   their lists;
4. the case's diagnostics reduce this step's figures into a row (one more collective).

The energy the sources put in and took out is integrated with the integrator's own
stage weights, so the ledger closes to round-off with a conservative scheme.
"""

from __future__ import annotations

import time
from collections import defaultdict

import numpy as np

from psph.physics.effects.base import Update


class Simulation:
    """A set-up discretisation, its state, its effects and its step.

    ``built``: the :class:`psph.stepping.discretisation.Discretisation`; ``context``: the effects'
    :class:`psph.physics.effects.base.Context`; ``checks``: objects with ``local_figures(sim)``
    and ``verdict(sim, totals)`` (the watchdog); ``diagnostics(sim, absorbed, lost)``:
    the case's row of this step, or None for a bare ``{"step", "time"}``.
    """

    def __init__(self, built, field, context=None, effects=(), checks=(), diagnostics=None,
                 relabelled=()):
        self.built = built
        self.comm = built.comm
        self.particles = built.particles
        self.halo = built.halo
        self.operator = built.operator
        self.stability = built.stability
        self.steps = built.steps
        self.dt = built.dt
        self.alpha = built.alpha
        self.integrator = built.integrator
        self.t_begin = built.t_begin
        self.field = field
        self.context = context
        self.effects = list(effects)
        self.sources = [e for e in self.effects if e.kind == "source"] + [
            c for e in self.effects for c in e.companions()]
        # (source, puts energy in?, its timer's name): decided once, not in the rate
        self._sources = [(e, e.ledger == "absorbed", e.name) for e in self.sources]
        self.updates = [e for e in self.effects if isinstance(e, Update)]
        self.state_change = next((e for e in self.effects if e.kind == "state"), None)
        self.checks = list(checks)
        self.diagnostics = diagnostics
        self.relabelled = list(relabelled)  # called (collectively) after the labels' halo
        n = self.particles.n_owned
        self.previous = np.empty(n)
        if context is not None:
            context.previous = self.previous
        self.step_index = 0
        self.t = self.t_begin
        self.stopped = False  # an observer may end the run early (e.g. on a non-finite value)
        self.timers = defaultdict(float)
        self._stage_power = []
        self._temperature = (np.empty(self.particles.n_local) if self.state_change is not None
                             else None)
        written = {f for e in self.updates for f in e.writes}
        needed = {f for e in self.effects for f in e.halo}
        arrays = {"label": None if context is None else context.label}
        self._halo_after_updates = [arrays[f] for f in sorted(written & needed) if f in arrays
                                    and arrays[f] is not None]
        if self.effects:  # e.g. faces held at a temperature from the start (collective)
            energy = sum(e.initialise(self.field[:n]) for e in self.effects)
            self.halo.update(self.field)
            if context is not None and context.ledger is not None:
                context.ledger.absorbed += self.comm.sum(energy)

    def effect(self, name: str):
        """The effect called ``name`` (for tests and scripts; None if the scene lacks it)."""
        return next((e for e in self.effects if e.name == name), None)

    # --- the rate ------------------------------------------------------------------
    def temperature(self, field) -> np.ndarray:
        """``T`` of a state array (owned and ghost): the state itself, or through the
        state-change effect."""
        if self.state_change is None:
            return field
        return self.state_change.temperature(field, self._temperature)

    def temperature_and_conducted(self, field):
        """``(T, the field conduction acts on)`` of a state array (owned and ghost)."""
        if self.state_change is None:
            return field, field
        return self.state_change.temperature_and_conducted(field, self._temperature)

    def rate(self, field, t, out):
        """``du/dt`` of the owned particles into ``out`` (the integrators' callback)."""
        t0 = time.perf_counter()
        if field is not self.field:  # the ghosts of self.field are current between steps
            self.halo.update(field)
        temperature, conducted = self.temperature_and_conducted(field)
        if self.context is not None:
            self.context.conducted = conducted
        self.operator.apply(conducted, out, self.alpha)
        t1 = time.perf_counter()
        self.timers["conduction"] += t1 - t0
        absorbed = 0.0
        lost = 0.0
        for effect, puts_in, timer in self._sources:
            power = effect.add_rate(temperature, t, out)
            if puts_in:
                absorbed += power
            else:
                lost += power
            t2 = time.perf_counter()
            self.timers[timer] += t2 - t1
            t1 = t2
        self._stage_power.append((absorbed, lost))

    # --- one step ------------------------------------------------------------------
    def step(self) -> dict:
        """Advance one step; return this step's row (the same on every rank)."""
        n = self.particles.n_owned
        dt = self.dt
        self.previous[:] = self.field[:n]
        self._stage_power.clear()
        self.integrator.step(self.field, self.t, dt, self.rate)
        t0 = time.perf_counter()
        self.halo.update(self.field)  # keeps the invariant that rate relies on
        self.timers["conduction"] += time.perf_counter() - t0
        weights = self.integrator.weights
        absorbed = dt * sum(b * p[0] for b, p in zip(weights, self._stage_power))
        lost = dt * sum(b * p[1] for b, p in zip(weights, self._stage_power))
        self.step_index += 1
        self.t = self.t_begin + self.step_index * dt
        self._after_step()
        if self.diagnostics is None:
            return {"step": self.step_index, "time": self.t}
        return self.diagnostics(self, absorbed, lost)

    def _after_step(self):
        """Checks and updates, with their one sum over ranks (step 2 and 3 above)."""
        if not (self.checks or self.updates):
            return
        updates = []
        for update in self.updates:  # first: removal marks (and cascades) what leaves
            t1 = time.perf_counter()
            updates.append(update.local_figures(self.field))
            self.timers[update.name] += time.perf_counter() - t1
        figures = [check.local_figures(self) for check in self.checks] + updates
        totals = self.comm.sum_array([x for part in figures for x in part])
        start = 0
        for check, part in zip(self.checks, figures):
            check.verdict(self, totals[start : start + len(part)])
            start += len(part)
        t1 = time.perf_counter()  # the sum's wait for the slowest rank is no effect's
        changed = 0
        for update, part in zip(self.updates, figures[len(self.checks):]):
            changed += update.after_step(self.field, self.t, totals[start : start + len(part)])
            start += len(part)
            t2 = time.perf_counter()
            self.timers[update.name] += t2 - t1
            t1 = t2
        if changed:  # a global count: every rank takes this branch together
            for array in self._halo_after_updates:
                self.halo.update(array)
            for hook in self.relabelled:
                hook()
            t1 = time.perf_counter()
            self.timers["labels"] += t1 - t2  # the halo of what the updates wrote
            for source in self.sources:
                source.refresh(self.context.changed)
            self.context.changed[:] = False
            self.timers["refresh"] += time.perf_counter() - t1

    # --- checkpoints ---------------------------------------------------------------
    def state(self) -> dict:
        ledger = self.context.ledger if self.context is not None else None
        n = self.particles.n_owned
        return {"gid": self.particles.gid[:n], "field": self.field[:n], "step": self.step_index,
                "stability": self.stability,
                "ledger": None if ledger is None else ledger.as_dict()}

    def verify(self, state: dict) -> str | None:
        """Why the checkpoint's ``state`` cannot be restored here (None if it can)."""
        n = self.particles.n_owned
        if not np.array_equal(state["gid"], self.particles.gid[:n]):
            return ("the checkpoint does not match this decomposition (its ranks own other "
                    "particles)")
        return None

    def restore(self, state: dict) -> None:
        n = self.particles.n_owned
        self.field[:n] = state["field"]
        self.halo.update(self.field)
        self.step_index = int(state["step"])
        self.t = self.t_begin + self.step_index * self.dt
        self.stability.update(state["stability"])
        if state["ledger"] is not None:
            self.context.ledger.restore(state["ledger"])

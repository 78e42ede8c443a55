"""Removal of material, with the label update of :mod:`psph.physics.candidates`.

Three models, named by ``effects.removal.model`` (``docs/physics-models.md``):
``"threshold"``, the seed's, removes a particle at ``T >= T_m`` and it takes all its
energy with it; ``"melt"`` removes it once fully molten (``u >= u(T_l)`` with all of
``L_f``) and ``"vaporisation"`` once it has taken all of ``L_v`` at the boiling point;
these two need ``[effects.enthalpy]``, and a removed particle takes exactly the
threshold's enthalpy: what it received above it within the step goes on, so no flux is
lost. With ``excess = "down"`` (the default) it goes down the particle's beam column, the
direction the front moves: to the live particle below, which melts in turn if that
takes it past the threshold and passes its own excess on, so a fast front moves as
many layers in a step as its energy melts (a column lies on one rank, so the cascade
is local; its molten flags then go through the halo). A particle at the bottom of its
column keeps its excess and takes it out. With ``"neighbours"`` the excess goes to the
particle's live nearest neighbours in equal parts (across ranks through the halo), one
layer a step. The threshold model is described below.

After every step: particles with ``T >= T_m`` melt and are deleted; their neighbours
become surface particles (seed section 3.2). Under MPI every rank marks its ghosts
molten too, from their current fields and labels (the same test on the same values as
their owners), so a particle next to a molten particle on another rank becomes surface
in the same step, and every rank rebuilds the rows that saw a molten particle; the new
labels then go through the halo (the step exchanges them: ``writes`` and ``halo``).
Each removed particle carries its energy ``rho c_p V (T - T_0)`` out of the stored
energy into the ledger's "removed" account; the time it went is kept
(``removed_time``, an output field).
"""

from __future__ import annotations


import numpy as np
from numba import njit

from psph.physics.candidates import mark_candidates
from psph.geometry import labels
from psph.config.effects.removal import RemovalParams
from psph.physics.effects.base import Update, register
from psph.geometry.labels import REMOVED


@register
class Removal(Update):
    name = "removal"
    Params = RemovalParams
    reads = ("temperature", "label")
    writes = ("label", "operator")
    halo = ("temperature", "label")  # ghosts are marked molten from their own values

    def __init__(self, params: RemovalParams, context):
        super().__init__(params, context)
        ctx = context
        self.threshold = removal_state(params.model, ctx.material, ctx.state_change)
        self.pass_on = params.model != "threshold"  # the seed's takes all its energy
        self.down = self.pass_on and params.excess == "down"
        self.below = _below(ctx.ijk, ctx.n_owned) if self.down else None
        self.early = np.zeros(ctx.n_owned)  # how long before the step's end each went (down)
        self.excess = np.zeros(ctx.particles.n_local) if self.pass_on else None
        n, n_local = ctx.n_owned, ctx.particles.n_local
        self.molten = np.zeros(n_local, dtype=np.uint8)
        self.nearest = params.candidates == "nearest"
        self.removed_time = np.full(n, np.nan)
        self._affected = np.zeros(n, dtype=np.bool_)
        self.alive = ctx.label != labels.REMOVED

    def state(self) -> dict:
        return {"removed_time": self.removed_time}

    def restore(self, state: dict) -> None:
        self.removed_time[:] = state["removed_time"]
        self.alive = self.context.label != labels.REMOVED  # the labels were restored first

    def output_fields(self) -> dict:
        return {"removed_time": self.removed_time}

    def local_figures(self, field) -> list:
        """Step 1 on this rank: mark the molten particles, owned and ghost (the ghosts'
        fields and labels are current, so every rank sees the same flags without an
        exchange); return the owned ones' count and energy, for the step's sum."""
        ctx = self.context
        material = ctx.material
        self.gone = _mark_molten(field, ctx.label, self.threshold, ctx.n_owned, self.molten)
        if self.down and self.gone.size:  # the excess down the columns, melting as it goes
            top_first = self.gone[np.argsort(-ctx.ijk[self.gone, 2], kind="stable")]
            self.gone, _ = _pass_down(top_first, self.below, ctx.label, self.molten, field,
                                      ctx.previous, ctx.heat_capacity, self.threshold, ctx.dt,
                                      self.early)
        gone = self.gone
        energy = float(np.dot(ctx.heat_capacity[gone],
                              field[gone] - material.initial_temperature))
        if self.pass_on and not self.down and gone.size:  # the excess stays behind
            op = ctx.operator
            energy -= _share_excess(gone, *op.columns(), ctx.ijk, ctx.label,
                                    self.molten, field, ctx.heat_capacity, self.threshold,
                                    self.excess)
        return [float(gone.size), energy]

    def after_step(self, field, t, totals) -> int:
        """Steps 2 to 4 at time ``t`` (end of the step), given the sums over ranks of
        :meth:`local_figures`; return the global number of particles removed."""
        count, energy = totals
        if count == 0:
            return 0
        ctx = self.context
        n = ctx.n_owned
        label = ctx.label
        molten = self.molten
        gone = self.gone
        ctx.ledger.removed += float(energy)
        op = ctx.operator
        if self.down:  # the owners' cascades, which the other ranks could not see
            ctx.halo.update(molten)
        ghosts = np.flatnonzero(molten[n:])
        check = op.rows_listing(gone, ghosts)  # the rows that may see a molten particle
        affected = self._affected  # all False between calls
        mark_candidates(*op.columns(), check, molten, label, ctx.ijk, self.nearest, affected)
        hit = check[affected[check]]
        affected[hit] = False
        label[gone] = labels.REMOVED
        self.removed_time[gone] = t - self.early[gone] if self.down else t
        self.alive[gone] = False
        self.alive[n + ghosts] = False
        rows = np.union1d(hit, gone)
        ctx.changed[rows] = True  # for the sources' refresh
        ctx.rebuild_rows(rows, self.alive, cut=hit)
        if self.pass_on:  # the excess to the live neighbours, across ranks (collective)
            if not self.down:
                ctx.halo.accumulate(self.excess)
                field[:n] += self.excess[:n] / ctx.heat_capacity
                self.excess[:] = 0.0
            ctx.halo.update(field)
        return int(count)


def removal_state(model, material, state_change) -> float:
    """The state at which a particle leaves: ``T_m`` (threshold; through ``T(u)`` with an
    enthalpy), the liquidus with all of ``L_f`` (melt), or the boiling point with all of
    ``L_v`` (vaporisation)."""
    if state_change is None:
        return material.melting_temperature  # u = T: the seed's comparison, bit for bit
    if model == "threshold":
        return state_change.state_at(material.melting_temperature)
    if model == "melt":
        return state_change.state_at(material.liquidus, after_step=True)
    return state_change.state_at(material.boiling_temperature, after_step=True)


@njit(cache=True)
def _share_excess(gone, ptr, end, col, ijk, label, molten, field, heat_capacity, threshold,
                  share):
    """Give the enthalpy of each removed particle above ``threshold`` to its live, not
    molten, nearest lattice neighbours (owned or ghost), in equal parts (J, into
    ``share``); return the energy placed. A particle with no such neighbour keeps it."""
    placed = 0.0
    for m in range(gone.shape[0]):
        g = gone[m]
        excess = heat_capacity[g] * (field[g] - threshold)
        if excess <= 0.0:
            continue
        count = 0
        for k in range(ptr[g], end[g]):
            j = col[k]
            if (label[j] != REMOVED and molten[j] == 0 and abs(ijk[j, 0] - ijk[g, 0]) <= 1
                    and abs(ijk[j, 1] - ijk[g, 1]) <= 1 and abs(ijk[j, 2] - ijk[g, 2]) <= 1):
                count += 1
        if count == 0:
            continue
        part = excess / count
        for k in range(ptr[g], end[g]):
            j = col[k]
            if (label[j] != REMOVED and molten[j] == 0 and abs(ijk[j, 0] - ijk[g, 0]) <= 1
                    and abs(ijk[j, 1] - ijk[g, 1]) <= 1 and abs(ijk[j, 2] - ijk[g, 2]) <= 1):
                share[j] += part
        placed += excess
    return placed


def _below(ijk, n_owned) -> np.ndarray:
    """The owned particle under each owned particle in its lattice column (-1: none)."""
    ijk = np.asarray(ijk[:n_owned], dtype=np.int64)
    below = np.full(n_owned, -1, dtype=np.int64)
    if n_owned == 0:
        return below
    first = ijk.min(axis=0)
    shape = ijk.max(axis=0) - first + 1
    rel = ijk - first
    key = rel[:, 0] + shape[0] * (rel[:, 1] + shape[1] * rel[:, 2])
    grid = np.full(int(np.prod(shape)), -1, dtype=np.int64)
    grid[key] = np.arange(n_owned)
    has = rel[:, 2] > 0
    below[has] = grid[key[has] - shape[0] * shape[1]]
    return below


@njit(cache=True)
def _pass_down(gone, below, label, molten, field, previous, heat_capacity, threshold, dt,
               early):
    """(``gone`` ordered top first.) Pass each removed particle's state above
    ``threshold`` to the live particle below it (in J, so energy is exact), leaving it at
    the threshold; a particle that this takes past the threshold is marked molten and
    passes its own excess on. Returns the owned molten particles (the cascade's added)
    and the most layers one column lost.

    ``early[g]`` gets how long before the step's end ``g`` went (within ``[0, dt]``): the
    energy it passed on arrived at the rate its column's top took heat in the step
    (``C (u - u_start) / dt``), so it went that long before the end; the front's times
    then do not jump by whole steps."""
    n = below.shape[0]
    work = np.empty(2 * n + 1, dtype=np.int64)
    count = gone.shape[0]
    work[:count] = gone  # the top of each column first
    done = np.zeros(n, dtype=np.bool_)
    depth = np.zeros(n, dtype=np.int64)  # layers melted above, within this step
    power = np.zeros(n)  # the rate (W) at which the column's top took heat in the step
    for m in range(count):
        g = gone[m]
        power[g] = heat_capacity[g] * (field[g] - previous[g]) / dt
    layers = 1
    m = 0
    while m < count:
        g = work[m]
        m += 1
        done[g] = True
        excess = heat_capacity[g] * (field[g] - threshold)
        early[g] = min(dt, max(0.0, excess / power[g])) if power[g] > 0.0 else 0.0
        b = below[g]
        if not excess < np.inf:  # not finite: it stays, for the watchdog to name
            continue
        if excess <= 0.0 or b < 0 or label[b] == REMOVED:
            continue  # a particle at the bottom of its column takes its excess out
        field[b] += excess / heat_capacity[b]
        field[g] = threshold
        if field[b] < threshold:
            continue
        depth[b] = max(depth[b], depth[g] + 1)
        layers = max(layers, depth[b] + 1)
        power[b] = max(power[b], power[g])
        if molten[b] == 0 or done[b]:  # newly molten, or done already: (again) in line
            molten[b] = 1
            done[b] = False
            if count == work.shape[0]:
                grown = np.empty(2 * work.shape[0], dtype=np.int64)
                grown[:count] = work[:count]
                work = grown
            work[count] = b
            count += 1
    out = np.empty(count, dtype=np.int64)
    k = 0
    seen = np.zeros(n, dtype=np.bool_)
    for q in range(count):
        g = work[q]
        if not seen[g]:
            seen[g] = True
            out[k] = g
            k += 1
    return np.sort(out[:k]), layers


@njit(cache=True)
def _mark_molten(field, label, melting, n_owned, molten):
    """``molten[i] = T_i >= T_m`` for the live particles (owned and ghost), 0 otherwise;
    returns the owned molten indices."""
    gone = np.empty(n_owned, dtype=np.int64)
    count = 0
    for i in range(field.shape[0]):
        m = field[i] >= melting and label[i] != REMOVED
        molten[i] = m
        if m and i < n_owned:
            gone[count] = i
            count += 1
    return gone[:count]


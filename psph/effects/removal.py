"""Removal at the melting point, with the label update of :mod:`psph.labels`.

After every step: particles with ``T >= T_m`` melt and are deleted; their neighbours
become surface particles (seed section 3.2). Under MPI the molten flags and then the
labels go through the halo, so a particle next to a molten particle on another rank
becomes surface in the same step, and every rank rebuilds the rows that saw a molten
particle. Each removed particle carries its energy ``rho c_p V (T - T_0)`` out of the
stored energy into the ledger's "removed" account.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from psph import checks, labels


@dataclass(frozen=True)
class RemovalParams:
    """``[effects.removal]``; the melting temperature is ``material.melting_temperature``."""

    candidates: str = "nearest"  # "nearest" (26 lattice neighbours) or "support" (2h)

    def __post_init__(self):
        checks.choice("effects.removal", "candidates", self.candidates, labels.CANDIDATE_RULES)


class Removal:
    name = "removal"
    kind = "update"
    Params = RemovalParams

    def __init__(self, params: RemovalParams, sim):
        self.params = params
        self.sim = sim
        self.molten = np.zeros(sim.particles.n_local, dtype=np.uint8)
        self.nearest = params.candidates == "nearest"
        # rows whose support lost a particle: assembled with the surface scheme (stable
        # PSE by default) instead of the interior scheme, see numerics.truncated_rows
        self.truncated = np.zeros(sim.particles.n_owned, dtype=np.bool_)
        self.truncate_to_surface = sim.config.numerics.truncated_rows == "surface_scheme"
        self._ghost_rows = self._ghost_to_rows(sim.operator, sim.particles.n_owned,
                                               sim.particles.n_local)

    def _rows_to_check(self, gone):
        """Owned rows that may see a molten particle: the neighbours of the owned molten
        ones (neighbour lists are symmetric), plus the owned rows that list a molten
        ghost (from the set-up's ghost-to-row map, a superset of the current lists)."""
        sim = self.sim
        op = sim.operator
        n = sim.particles.n_owned
        rows = labels.neighbours_of(op.ptr, op.end, op.col, gone, n)
        ghosts = np.flatnonzero(self.molten[n:])
        if ghosts.size == 0:
            return rows
        ptr, owners = self._ghost_rows
        lists = [owners[ptr[g] : ptr[g + 1]] for g in ghosts]
        return np.unique(np.concatenate([rows, *lists]))

    @staticmethod
    def _ghost_to_rows(op, n_owned, n_local):
        """For each ghost, the owned rows whose neighbour list contains it (CSR)."""
        slots, owner = op.entries()
        cols = op.col[slots].astype(np.int64)
        is_ghost = cols >= n_owned
        g, o = cols[is_ghost] - n_owned, owner[is_ghost]
        order = np.argsort(g, kind="stable")
        ptr = np.zeros(n_local - n_owned + 1, dtype=np.int64)
        np.cumsum(np.bincount(g, minlength=n_local - n_owned), out=ptr[1:])
        return ptr, o[order]

    def after_step(self, field, t) -> int:
        """Apply the four steps at time ``t`` (end of the step); return the global
        number of particles removed."""
        sim = self.sim
        n = sim.particles.n_owned
        label = sim.label
        molten = self.molten
        molten[:] = 0
        melt = (field[:n] >= sim.melting_temperature) & (label[:n] != labels.REMOVED)
        molten[:n] = melt
        gone = np.flatnonzero(melt)
        energy = float(np.dot(sim.heat_capacity[gone], field[gone] - sim.initial_temperature))
        count, energy = sim.comm.sum_array([gone.size, energy])
        if count == 0:
            return 0
        sim.ledger.removed += float(energy)
        sim.halo.update(molten)
        op = sim.operator
        affected = np.zeros(n, dtype=np.bool_)
        labels.mark_candidates(op.ptr, op.end, op.col, self._rows_to_check(gone), molten,
                               label, sim.ijk, self.nearest, affected)
        label[gone] = labels.REMOVED
        sim.removed_time[gone] = t
        sim.removed_temperature[gone] = field[gone]
        sim.halo.update(label)
        alive = label != labels.REMOVED
        rows = np.flatnonzero(affected | melt)
        sim.changed |= affected | melt  # for the sources' refresh
        if self.truncate_to_surface:
            self.truncated |= affected
        op.rebuild_rows(rows, sim.particles.positions, sim.particles.volume, alive,
                        labels.is_surface(label[:n]) | self.truncated)
        sim.check_stability(op.stability_bound(rows))
        return int(count)

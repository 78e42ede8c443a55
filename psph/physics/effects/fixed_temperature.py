"""Faces held at a fixed temperature (``[effects.fixed_temperature]``): a Dirichlet
condition for the verification cases (the Stefan front, the ``k(T)`` slab).

After every step (and before the first) the particles of the held layers get the state
of their temperature back; the energy that takes goes into the ledger, as absorbed
(heating) or lost (cooling), so the ledger still closes to round-off. ``layers`` holds
that many lattice layers at each named face; with a ``profile`` of ``(z, T)`` points
they take ``T(z)`` from it instead of the face's constant (a band of the exact solution
beyond the face, as the Gaussian pulse's fixed layer: the mirror walls then never see
the held face, whose even images would be an insulated face instead).
"""

from __future__ import annotations

import math

import numpy as np

from psph.config.effects.fixed_temperature import FixedTemperatureParams
from psph.physics.effects.base import Update, register


@register
class FixedTemperature(Update):
    name = "fixed_temperature"
    Params = FixedTemperatureParams
    reads = ("temperature",)
    writes = ("temperature",)

    def __init__(self, params, context):
        super().__init__(params, context)
        ctx = context
        n = ctx.n_owned
        nz = ctx.lattice.counts[2]
        rows, targets = [], []
        k = params.layers
        z = ctx.particles.positions[:n, 2]
        faces = ((ctx.ijk[:n, 2] >= nz - k, params.top), (ctx.ijk[:n, 2] < k, params.bottom))
        if params.surface:
            faces = ((ctx.workpiece.held(ctx.ijk[:n], k), params.surface),)
        for held, temperature in faces:
            if temperature:
                chosen = np.flatnonzero(held)
                if params.profile:
                    zs, ts = np.array(params.profile).T
                    t = np.interp(z[chosen], zs, ts)
                else:
                    t = np.full(chosen.size, temperature)
                sc = ctx.state_change
                rows.append(chosen)
                targets.append(np.array([sc.state_at(x) for x in t]) if sc is not None else t)
        self.rows = np.concatenate(rows)
        self.target = np.concatenate(targets)

    def _energy(self, field) -> tuple[float, float]:
        delta = self.context.heat_capacity[self.rows] * (self.target - field[self.rows])
        return float(delta[delta > 0].sum()), float(-delta[delta < 0].sum())

    def initialise(self, field) -> float:
        gain, loss = self._energy(field)
        field[self.rows] = self.target
        return gain - loss

    def local_figures(self, field) -> list:
        return list(self._energy(field))

    def after_step(self, field, t, totals) -> int:
        gain, loss = totals
        ledger = self.context.ledger
        ledger.absorbed += float(gain)
        ledger.lost += float(loss)
        field[self.rows] = self.target
        self.context.halo.update(field)
        return 0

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
from dataclasses import dataclass

import numpy as np

from psph import checks
from psph.effects.base import Update, register


@dataclass(frozen=True)
class FixedTemperatureParams:
    """``[effects.fixed_temperature]``: K; 0 leaves that face free."""

    top: float = 0.0  # the face z = lz
    bottom: float = 0.0  # the face z = 0
    surface: float = 0.0  # the whole surface (every face of the box, or of a part)
    layers: int = 1  # lattice layers held at each named face
    profile: tuple = ()  # ((z, T), ...): the held particles take T(z) (m, K)

    def __post_init__(self):
        s = "effects.fixed_temperature"
        checks.non_negative(s, self, "top", "bottom", "surface")
        if not (self.top or self.bottom or self.surface):
            raise ValueError("effects.fixed_temperature: give top, bottom or surface (K)")
        if self.surface and (self.top or self.bottom):
            raise ValueError(f"{s}.surface holds every face, top and bottom included: give "
                             f"surface alone, or top and bottom")
        if not (isinstance(self.layers, int) and not isinstance(self.layers, bool)
                and self.layers >= 1):
            raise ValueError(f"{s}.layers = {self.layers!r} must be a whole number of at least 1")
        if self.profile:
            try:
                points = tuple((float(z), float(t)) for z, t in self.profile)
            except (TypeError, ValueError):
                raise ValueError(f"{s}.profile = {self.profile!r} must be a list of [z, T] "
                                 f"pairs") from None
            zs = [z for z, _ in points]
            if (len(points) < 2 or any(b <= a for a, b in zip(zs, zs[1:]))
                    or not all(map(math.isfinite, zs))
                    or not all(math.isfinite(t) and t > 0 for _, t in points)):
                raise ValueError(f"{s}.profile needs at least two [z, T] points, z increasing, "
                                 f"T finite and above 0 K")
            object.__setattr__(self, "profile", points)


@register
class FixedTemperature(Update):
    name = "fixed_temperature"
    Params = FixedTemperatureParams
    reads = ("temperature",)
    writes = ("temperature",)

    @classmethod
    def check_scene(cls, params, config) -> None:
        if config.domain.is_solid and (params.top or params.bottom):
            raise ValueError("effects.fixed_temperature.top and .bottom hold the box's faces; "
                             "a part (domain.mesh or domain.parts) has none: use surface")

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

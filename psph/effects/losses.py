"""Surface losses (seed eq. 3): ``q_l = h_c (T_s - T_inf) + eps sigma (T_s^4 - T_inf^4)``,
as two effects, ``[effects.convection]`` and ``[effects.radiation]``.

Both act on every live surface particle (WALL and SURFACE: every free surface) with
the area it represents: its share of the box's faces for a particle on an outer face
(:meth:`psph.lattice.Lattice.face_areas`; they add up to the box's area exactly), or of
a part's mesh (:mod:`psph.geometry.surface`; they add up to the mesh's area), and
``dx^2`` for a particle on a surface opened by removal. The cooling of particle ``i``
is ``dT_i/dt -= q_l(T_i) A_i / (rho c_p V_i)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from psph import checks, labels
from psph.effects.base import Source, register


class _SurfaceLoss(Source):
    ledger = "lost"
    reads = ("temperature", "label")

    def __init__(self, params, context):
        super().__init__(params, context)
        n = context.n_owned
        self.initial_area = context.workpiece.surface_area(context.particles.gid[:n])
        self.initial = labels.is_surface(context.label[:n])  # the workpiece's own surface
        self.surface = labels.SurfaceList(n)
        self.refresh()

    def refresh(self, changed=None):
        """The live surface particles, their areas and ``A_i / (rho c_p V_i)``; after a
        step's label changes (``changed``) only the changed particles' entries are made
        (a gather over the whole surface from arrays over every particle cost 0.7 ms a
        call at 1.6M)."""
        ctx = self.context
        if changed is None:
            self.index = self.surface.reset(ctx.label)
            self.area, self.per_kelvin = self._areas(self.index)
        else:
            self.index = self.surface.update(ctx.label, changed, np.flatnonzero(changed))
            area, per_kelvin = self._areas(self.surface.added)
            self.area = self.surface.splice(self.area, area)
            self.per_kelvin = self.surface.splice(self.per_kelvin, per_kelvin)

    def _areas(self, rows):
        ctx = self.context
        area = np.where(self.initial[rows], self.initial_area[rows], ctx.lattice.dx**2)
        return area, area / ctx.heat_capacity[rows]

    def add_rate(self, temperature, t, out) -> float:
        flux = self.flux(temperature[self.index])
        out[self.index] -= flux * self.per_kelvin
        return float(np.dot(flux, self.area))


@dataclass(frozen=True)
class ConvectionParams:
    """``[effects.convection]`` (seed table 2)."""

    coefficient: float = 20.0  # h_c, W/(m^2 K)
    ambient: float = 300.0  # T_inf, K

    def __post_init__(self):
        checks.non_negative("effects.convection", self, "coefficient")
        checks.temperature("effects.convection", self, "ambient")


@register
class Convection(_SurfaceLoss):
    name = "convection"
    Params = ConvectionParams

    def flux(self, temperature):
        return self.params.coefficient * (temperature - self.params.ambient)


@dataclass(frozen=True)
class RadiationParams:
    """``[effects.radiation]`` (seed table 2)."""

    emissivity: float = 0.4
    stefan_boltzmann: float = 5.67e-8  # W/(m^2 K^4), the seed's value
    ambient: float = 300.0  # K

    def __post_init__(self):
        checks.fraction("effects.radiation", self, "emissivity")
        checks.positive("effects.radiation", self, "stefan_boltzmann")
        checks.temperature("effects.radiation", self, "ambient")


@register
class Radiation(_SurfaceLoss):
    name = "radiation"
    Params = RadiationParams

    def flux(self, temperature):
        p = self.params
        return p.emissivity * p.stefan_boltzmann * (temperature**4 - p.ambient**4)

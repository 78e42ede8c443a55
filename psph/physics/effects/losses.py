"""Surface losses (seed eq. 3): ``q_l = h_c (T_s - T_inf) + eps sigma (T_s^4 - T_inf^4)``,
as two effects, ``[effects.convection]`` and ``[effects.radiation]``.

Both act on every live surface particle (WALL and SURFACE: every free surface) with
the area it represents: its share of the box's faces for a particle on an outer face
(:meth:`psph.numerics.lattice.Lattice.face_areas`; they add up to the box's area exactly), or of
a part's mesh (:mod:`psph.geometry.surface`; they add up to the mesh's area), and
``dx^2`` for a particle on a surface opened by removal. The cooling of particle ``i``
is ``dT_i/dt -= q_l(T_i) A_i / (rho c_p V_i)``.
"""

from __future__ import annotations


import numpy as np

from psph.physics.absorbers import SurfaceList
from psph.geometry import labels
from psph.config.effects.losses import ConvectionParams, RadiationParams
from psph.physics.effects.base import Source, register


class _SurfaceLoss(Source):
    ledger = "lost"
    reads = ("temperature", "label")

    def __init__(self, params, context):
        super().__init__(params, context)
        n = context.n_owned
        self.initial_area = context.workpiece.surface_area(context.particles.gid[:n])
        self.initial = labels.is_surface(context.label[:n])  # the workpiece's own surface
        self.surface = SurfaceList(n)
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


@register
class Convection(_SurfaceLoss):
    name = "convection"
    Params = ConvectionParams

    @classmethod
    def stiffness(cls, params, config) -> float:
        """``h_c A / (rho c V)``, ``A / V`` at most :data:`AREA_PER_VOLUME` / dx."""
        return params.coefficient * AREA_PER_VOLUME / _rho_c_dx(config)

    def flux(self, temperature):
        return self.params.coefficient * (temperature - self.params.ambient)


def hottest(config) -> float:
    """The highest temperature a run's particles keep to the end of a step: the removal's
    threshold (the seed's ``T_m``, the liquidus, the boiling point) with a removal, else
    the material's boiling or melting point, or the hottest held face."""
    m = config.material
    effects = config.effects.named()
    removal = effects.get("removal")
    held = effects.get("fixed_temperature")
    faces = [] if held is None else [held.top, held.bottom, held.surface]
    if removal is not None:
        hot = {"threshold": m.melting_temperature, "melt": m.liquidus,
               "vaporisation": m.boiling_temperature or m.liquidus}[removal.model]
    else:
        hot = m.boiling_temperature or m.melting_temperature
    return float(max([hot, m.initial_temperature, *faces]))


def _rho_c_dx(config) -> float:
    """``rho c dx`` with the material's least ``c`` (J/(m^2 K))."""
    m = config.material
    c = min([m.heat_capacity, *(v for _, v in m.heat_capacity_table)])
    return m.density * c * config.domain.dx


AREA_PER_VOLUME = 6.0
"""The most surface a particle carries per volume, in 1/dx: a corner of the box (3/4 of
``dx^2`` on 1/8 of ``dx^3``)."""


@register
class Radiation(_SurfaceLoss):
    name = "radiation"
    Params = RadiationParams

    @classmethod
    def stiffness(cls, params, config) -> float:
        """``4 eps sigma T^3 A / (rho c V)`` at :func:`hottest`, ``A / V`` at most
        :data:`AREA_PER_VOLUME` / dx, ``c`` the material's least."""
        t = hottest(config)
        return (4.0 * params.emissivity * params.stefan_boltzmann * t**3
                * AREA_PER_VOLUME / _rho_c_dx(config))

    def flux(self, temperature):
        p = self.params
        return p.emissivity * p.stefan_boltzmann * (temperature**4 - p.ambient**4)

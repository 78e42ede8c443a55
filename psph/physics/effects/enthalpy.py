"""Enthalpy as the state variable: latent heats and temperature-dependent properties
(``[effects.enthalpy]``; ``docs/physics-models.md``).

The state of every particle becomes its enthalpy in temperature units (:mod:`psph.physics.thermo`):
``u = T_0 + (H(T) - H(T_0)) / c_ref``, integrated by ``rho c_ref du/dt = k_ref lap(theta)
+ sources``. The temperature that the sources, the watchdog and the output see is
``T(u)``; conduction acts on the Kirchhoff temperature ``theta(u)``, which is ``T(u)`` when
the conductivity is constant. The material gives the latent heat of fusion over the
solidus-to-liquidus range, the latent heat of vaporisation at the boiling point, and the
``k(T)`` and ``c(T)`` tables (:class:`psph.config.material.Material`); the stable step
uses the largest effective diffusivity over the whole range (:meth:`Thermo.max_diffusivity_ratio`).
Energy stays exact: the ledger's stored energy is ``sum rho c_ref V (u - T_0)``, which is
the enthalpy.
"""

from __future__ import annotations

import numpy as np

from psph.config.effects.enthalpy import EnthalpyParams
from psph.physics.effects.base import StateChange, register
from psph.physics.thermo import Thermo


def thermo_of(params: EnthalpyParams, material) -> Thermo:
    return Thermo(material, latent=params.latent_heat, tables=params.temperature_dependent)


@register
class Enthalpy(StateChange):
    name = "enthalpy"
    Params = EnthalpyParams
    reads = ("temperature",)

    def __init__(self, params, context):
        super().__init__(params, context)
        self.thermo = thermo_of(params, context.material)
        m = context.material
        self.kirchhoff = bool(params.temperature_dependent and m.conductivity_table)
        self._theta = np.empty(context.particles.n_local) if self.kirchhoff else None

    @classmethod
    def diffusivity_ratio(cls, params, config) -> float:
        return thermo_of(params, config.material).max_diffusivity_ratio()

    def temperature(self, state, out):
        return self.thermo.temperature(state, out)

    def temperature_and_conducted(self, state, out):
        if not self.kirchhoff:
            temperature = self.thermo.temperature(state, out)
            return temperature, temperature
        return self.thermo.temperature_and_kirchhoff(state, out, self._theta)  # one pass

    def initial_state(self, temperature):
        return self.thermo.state(temperature)

    def state_at(self, temperature, after_step=False) -> float:
        return float(self.thermo.state(temperature, after_step=after_step))

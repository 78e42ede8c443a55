"""``[effects.enthalpy]``: latent heats and temperature-dependent properties
(the model: :mod:`psph.physics.effects.enthalpy`)."""

from __future__ import annotations

from dataclasses import dataclass

from psph.config.effects.schemas import schema


@schema("enthalpy", order=0)
@dataclass(frozen=True)
class EnthalpyParams:
    """``[effects.enthalpy]``: which of the material's data to use."""

    latent_heat: bool = True  # the latent heats of fusion and vaporisation
    temperature_dependent: bool = True  # the k(T) and c(T) tables, if the material has them

    def __post_init__(self):
        for key in ("latent_heat", "temperature_dependent"):
            if not isinstance(getattr(self, key), bool):
                raise ValueError(f"effects.enthalpy.{key} = {getattr(self, key)!r} must be "
                                 f"true or false")

    def check_scene(self, config) -> None:
        m = config.material
        if not (m.latent_heat_fusion or m.latent_heat_vaporisation or m.conductivity_table
                or m.heat_capacity_table):
            raise ValueError(
                "[effects.enthalpy] needs a material with a latent heat or a property "
                "table (material.latent_heat_fusion, latent_heat_vaporisation, "
                "conductivity_table, heat_capacity_table), or a built-in one: material.name "
                "= 'ss316l'; without them the enthalpy is the temperature")

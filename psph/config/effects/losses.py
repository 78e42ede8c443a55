"""``[effects.convection]`` and ``[effects.radiation]``: the surface losses' keys (the
models: :mod:`psph.physics.effects.losses`)."""

from __future__ import annotations

from dataclasses import dataclass

from psph import require
from psph.config.effects.schemas import schema


@schema("convection", order=20)
@dataclass(frozen=True)
class ConvectionParams:
    """``[effects.convection]`` (seed table 2)."""

    coefficient: float = 20.0  # h_c, W/(m^2 K)
    ambient: float = 300.0  # T_inf, K

    def __post_init__(self):
        require.non_negative("effects.convection", self, "coefficient")
        require.temperature("effects.convection", self, "ambient")


@schema("radiation", order=30)
@dataclass(frozen=True)
class RadiationParams:
    """``[effects.radiation]`` (seed table 2)."""

    emissivity: float = 0.4
    stefan_boltzmann: float = 5.67e-8  # W/(m^2 K^4), the seed's value
    ambient: float = 300.0  # K

    def __post_init__(self):
        require.fraction("effects.radiation", self, "emissivity")
        require.positive("effects.radiation", self, "stefan_boltzmann")
        require.temperature("effects.radiation", self, "ambient")

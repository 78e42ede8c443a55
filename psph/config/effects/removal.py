"""``[effects.removal]``: when a particle leaves, and which particles become surface (the
model: :mod:`psph.physics.effects.removal`)."""

from __future__ import annotations

from dataclasses import dataclass

from psph import require
from psph.config.effects.schemas import schema

CANDIDATE_RULES = ("nearest", "support")
"""Which neighbours of a molten particle become surface: its 26 lattice neighbours, or its
whole kernel support (:mod:`psph.physics.candidates`)."""
MODELS = ("threshold", "melt", "vaporisation")
EXCESS_RULES = ("down", "neighbours")
"""Where a removed particle's enthalpy above the threshold goes (melt and vaporisation):
down its beam column, on through every particle it melts in turn (the front may move
several layers in a step), or to its 26 live lattice neighbours in equal parts."""


@schema("removal", order=50)
@dataclass(frozen=True)
class RemovalParams:
    """``[effects.removal]``: when a particle leaves, and which particles become surface."""

    candidates: str = "nearest"  # "nearest" (26 lattice neighbours) or "support" (2h)
    model: str = "threshold"  # T >= T_m (the seed's), "melt" (fully molten), "vaporisation"
    excess: str = "down"  # the enthalpy above the threshold: down the column, or "neighbours"

    def __post_init__(self):
        require.choice("effects.removal", "candidates", self.candidates, CANDIDATE_RULES)
        require.choice("effects.removal", "model", self.model, MODELS)
        require.choice("effects.removal", "excess", self.excess, EXCESS_RULES)

    def check_scene(self, config) -> None:
        if self.model == "threshold":
            return
        if config.effects.named().get("enthalpy") is None:
            raise ValueError(f"effects.removal.model = {self.model!r} needs [effects.enthalpy] "
                             f"(the latent heats are in the enthalpy); or use model = "
                             f"'threshold'")
        if self.model == "vaporisation" and not config.material.boiling_temperature:
            raise ValueError("effects.removal.model = 'vaporisation' needs "
                             "material.boiling_temperature (and latent_heat_vaporisation), "
                             "or a built-in material: material.name = 'ss316l'")

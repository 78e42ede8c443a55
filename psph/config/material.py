"""``[material]`` of a sheet: constant properties (the seed's), and optionally latent
heats, a melting range, a boiling point and temperature-dependent ``k(T)`` and ``c(T)``.

``name = "ss316l"`` (or another file of ``psph/materials/``) takes every value from that
built-in data file; keys given in the scene override it. The seed's scenes name no
material: their constants (seed table 2) are the defaults, and the seed's threshold
removal at ``melting_temperature`` needs nothing else.

The enthalpy (:mod:`psph.physics.thermo`) uses ``heat_capacity`` and ``conductivity`` as the
reference values ``c_ref`` and ``k_ref``; a table, when given, replaces the constant as
a function of temperature (piecewise linear between its points, constant beyond them).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from importlib import resources

from psph import require

MATERIALS_PACKAGE = "psph.materials"


def builtin_materials() -> list[str]:
    """The names of the built-in material files."""
    return sorted(p.name[:-5] for p in resources.files(MATERIALS_PACKAGE).iterdir()
                  if p.name.endswith(".toml"))


def read_material(name: str) -> dict:
    """The built-in material ``name``'s file: ``{"material": {...}, "sources": {...}}``."""
    known = builtin_materials()
    if name not in known:
        import difflib

        match = difflib.get_close_matches(name, known, n=1)
        hint = f" (did you mean {match[0]!r}?)" if match else ""
        raise ValueError(f"material.name = {name!r} is not a built-in material{hint}; "
                         f"choose one of {', '.join(repr(k) for k in known)}")
    with resources.files(MATERIALS_PACKAGE).joinpath(f"{name}.toml").open("rb") as f:
        return tomllib.load(f)


def _table(section, name, value) -> tuple:
    """A property table as a tuple of ``(T, value)`` float pairs, checked: at least two
    points, temperatures strictly increasing and above 0 K, values positive and finite."""
    try:
        points = tuple((float(t), float(v)) for t, v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{section}.{name} = {value!r} must be a list of [T, value] pairs"
                         ) from None
    if len(points) < 2:
        raise ValueError(f"{section}.{name} needs at least two [T, value] points, got "
                         f"{len(points)}")
    for k, (t, v) in enumerate(points):
        if not (math.isfinite(t) and math.isfinite(v) and t > 0 and v > 0):
            raise ValueError(f"{section}.{name}[{k}] = [{t!r}, {v!r}]: the temperature and "
                             f"the value must be finite and positive")
        if k and not t > points[k - 1][0]:
            raise ValueError(f"{section}.{name} is not increasing in T: point {k} has T = "
                             f"{t!r} K after {points[k - 1][0]!r} K")
    return points


@dataclass(frozen=True)
class Material:
    """``[material]``: stainless steel SS 316L (seed table 2) unless ``name`` says
    otherwise, SI units."""

    density: float = 7950.0  # kg/m^3
    heat_capacity: float = 470.0  # J/(kg K); c_ref with a heat_capacity_table
    conductivity: float = 20.0  # W/(m K); k_ref with a conductivity_table
    initial_temperature: float = 300.0  # T_0, K
    melting_temperature: float = 1723.0  # T_m, K: the seed's threshold removal
    name: str = ""  # a built-in material file (psph/materials/NAME.toml)
    solidus_temperature: float = 0.0  # T_s, K (0: melting_temperature)
    liquidus_temperature: float = 0.0  # T_l, K (0: melting_temperature)
    latent_heat_fusion: float = 0.0  # L_f, J/kg, spread over [T_s, T_l]
    boiling_temperature: float = 0.0  # T_v, K (0: none)
    latent_heat_vaporisation: float = 0.0  # L_v, J/kg, taken at T_v
    conductivity_table: tuple = ()  # ((T, k), ...): k(T), W/(m K)
    heat_capacity_table: tuple = ()  # ((T, c), ...): c(T), J/(kg K), without latent heat

    def __post_init__(self):
        s = "material"
        require.positive(s, self, "density", "heat_capacity", "conductivity")
        require.temperature(s, self, "initial_temperature", "melting_temperature")
        require.non_negative(s, self, "solidus_temperature", "liquidus_temperature",
                             "latent_heat_fusion", "boiling_temperature",
                             "latent_heat_vaporisation")
        for name in ("conductivity_table", "heat_capacity_table"):
            object.__setattr__(self, name, _table(s, name, getattr(self, name))
                               if getattr(self, name) else ())
        if not self.melting_temperature > self.initial_temperature:
            raise ValueError(
                f"material.melting_temperature = {self.melting_temperature!r} K must be above "
                f"material.initial_temperature = {self.initial_temperature!r} K"
            )
        t_s, t_l = self.solidus, self.liquidus
        if not self.initial_temperature < t_s:
            raise ValueError(f"material.solidus_temperature = {t_s!r} K must be above "
                             f"material.initial_temperature = {self.initial_temperature!r} K")
        if not t_l >= t_s:
            raise ValueError(f"material.liquidus_temperature = {t_l!r} K is below "
                             f"material.solidus_temperature = {t_s!r} K")
        if self.boiling_temperature and not self.boiling_temperature > t_l:
            raise ValueError(f"material.boiling_temperature = {self.boiling_temperature!r} K "
                             f"must be above the liquidus, {t_l!r} K")
        if self.latent_heat_vaporisation and not self.boiling_temperature:
            raise ValueError("material.latent_heat_vaporisation needs "
                             "material.boiling_temperature")

    @classmethod
    def preset(cls, name: str) -> dict:
        """The keys of the built-in material ``name`` (the scene reader's defaults)."""
        return dict(read_material(name)["material"])

    @property
    def solidus(self) -> float:
        return self.solidus_temperature or self.melting_temperature

    @property
    def liquidus(self) -> float:
        return self.liquidus_temperature or self.melting_temperature

    @property
    def diffusivity(self) -> float:
        """The reference diffusivity ``k_ref / (rho c_ref)``."""
        return self.conductivity / (self.density * self.heat_capacity)

"""Whether a laser run's temperatures stayed physical: the bar of the seed's study.

A run is *valid* when every temperature it produced was finite and inside the range a
discrete maximum principle allows (:func:`violations`):

- **below:** no live particle, at any step, before or after removal, fell below the
  coldest temperature the scene contains, ``min(T_0, T_inf)`` (the initial and the
  ambient temperatures), by more than :data:`UNDERSHOOT` (the corrected schemes have
  negative weights and may undershoot by a truncation error);
- **above:** no live particle, at the end of any step and *before* removal took the
  molten ones, rose above ``T_m + max_source_rise``. Every live particle is below ``T_m``
  when a step starts (removal takes the others); conduction with positive weights only
  averages, so a step can lift the hottest particle above ``T_m`` by at most what the
  sources alone give in one step (``dt`` times the largest heating rate,
  :meth:`psph.physics.effects.base.Source.max_heating_rate`). :data:`OVERSHOOT` allows the
  corrected schemes' truncation error on top, as a fraction of ``T_m - T_0``.

The maximum *after* removal is no test: removal deletes everything at ``T_m`` or above.
"""

from __future__ import annotations

import math

UNDERSHOOT = 1.0
"""K below the coldest temperature of the scene that a live particle may reach."""

OVERSHOOT = 0.0
"""Allowed overshoot above ``T_m + max_source_rise``, as a fraction of ``T_m - T_0``."""


def lowest_temperature(config) -> float:
    """``min(T_0, T_inf)``: the initial temperature and the losses' ambient ones."""
    ambients = [p.ambient for p in config.effects.named().values() if hasattr(p, "ambient")]
    return min([config.material.initial_temperature, *ambients])


def violations(summary: dict, config) -> list[str]:
    """The bounds of the module docstring that the run with ``summary`` breaks."""
    ex = summary["extremes"]
    mat = config.material
    out = []
    values = (ex["min_temperature_before_removal"], ex["max_temperature_before_removal"],
              ex["min_temperature"], summary["energy"]["relative_residual"])
    if not all(math.isfinite(v) for v in values):
        out.append("a temperature or the energy residual is not finite")
        return out
    floor = lowest_temperature(config) - UNDERSHOOT
    low = min(ex["min_temperature_before_removal"], ex["min_temperature"])
    if not low >= floor:
        out.append(f"min T = {low:.6g} K fell below {floor:.6g} K")
    ceiling = (mat.melting_temperature + ex["max_source_rise"]
               + OVERSHOOT * (mat.melting_temperature - mat.initial_temperature))
    if not ex["max_temperature_before_removal"] <= ceiling:
        out.append(f"max T before removal = {ex['max_temperature_before_removal']:.6g} K rose "
                   f"above T_m + the sources' largest one-step rise = {ceiling:.6g} K")
    return out


def validity(summary: dict, config) -> bool:
    """True when the run breaks none of the bounds (:func:`violations`)."""
    return not violations(summary, config)

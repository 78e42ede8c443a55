"""Effects: the physics a scene can switch on, one small class per effect.

A scene names its effects as tables, ``[effects.laser]``, ``[effects.convection]``,
``[effects.radiation]`` and ``[effects.removal]``; conduction is always on. Only the
effects a scene names are constructed, compiled, allocated and stepped: an absent
effect is a missing object, never a flag tested in a hot loop.

Two kinds:

- a **source** adds to ``dT/dt`` on some particles (:meth:`add_rate`) and reports the
  power it put in (``ledger = "absorbed"``) or took out (``ledger = "lost"``), for the
  energy balance. :meth:`refresh` rebuilds its particle lists after labels change.
- an **update** acts between steps (removal), in two calls: :meth:`local_figures`
  returns a few numbers of this rank (e.g. how many particles melted), which the step
  sums over ranks together with the watchdog's flag in one collective, and
  :meth:`after_step` then acts given those sums.

:data:`BUILT` counts the constructions of each effect, so tests can check that a scene
without an effect never builds it.
"""

from __future__ import annotations

from collections import Counter

BUILT: Counter = Counter()
"""How many times each effect has been constructed in this process."""


def registry() -> dict:
    """Effect name -> class, in the order effects are applied."""
    from psph.effects.laser import Laser
    from psph.effects.losses import Convection, Radiation
    from psph.effects.removal import Removal

    return {"laser": Laser, "convection": Convection, "radiation": Radiation, "removal": Removal}


def parameter_classes() -> dict:
    """Effect name -> frozen dataclass of its scene table."""
    return {name: cls.Params for name, cls in registry().items()}


def build(effect_params: dict, sim) -> list:
    """Construct the named effects (``name -> Params``) for ``sim``, in registry order."""
    built = []
    for name, cls in registry().items():
        params = effect_params.get(name)
        if params is None:
            continue
        BUILT[name] += 1
        built.append(cls(params, sim))
    return built

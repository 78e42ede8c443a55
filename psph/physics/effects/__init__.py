"""Effects: the physics a scene can switch on, one small class per effect.

The protocol (what an effect may be, read, write and keep) is :mod:`psph.physics.effects.base`.
Importing this package registers the built-in effects' models (their tables' schemas are
:mod:`psph.config.effects`); they apply in the schemas' explicit order:
``[effects.enthalpy]`` first, then ``[effects.laser]`` (:mod:`psph.physics.effects.laser`),
``[effects.convection]`` and
``[effects.radiation]`` (:mod:`psph.physics.effects.losses`),
``[effects.fixed_temperature]`` (:mod:`psph.physics.effects.fixed_temperature`) and
``[effects.removal]`` (:mod:`psph.physics.effects.removal`); the enthalpy
(:mod:`psph.physics.effects.enthalpy`) gives latent heats, ``k(T)`` and ``c(T)``.
"""

from __future__ import annotations

from psph.physics.effects import (enthalpy, fixed_temperature, laser, losses,  # noqa: F401
                                  removal)  # they register themselves
from psph.physics.effects.base import BUILT, build, register, registry

__all__ = ["BUILT", "build", "register", "registry"]

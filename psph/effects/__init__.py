"""Effects: the physics a scene can switch on, one small class per effect.

The protocol (what an effect may be, read, write and keep) is :mod:`psph.effects.base`.
Importing this package registers the built-in effects, in the order they are applied:
``[effects.laser]`` (:mod:`psph.effects.laser`), ``[effects.convection]`` and
``[effects.radiation]`` (:mod:`psph.effects.losses`), ``[effects.removal]``
(:mod:`psph.effects.removal`).
"""

from __future__ import annotations

from psph.effects import laser, losses, removal  # noqa: F401 - they register themselves
from psph.effects.base import BUILT, build, parameter_classes, register, registry

__all__ = ["BUILT", "build", "parameter_classes", "register", "registry"]

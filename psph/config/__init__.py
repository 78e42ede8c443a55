"""The scene schema: frozen, validated sections for every case, below the cases.

- :mod:`psph.config.registry`: case name -> configuration class;
- :mod:`psph.config.common`: the sections every case shares (one :class:`Numerics`);
- :mod:`psph.config.effects`: ``[effects.*]``, from the registry of effects;
- :mod:`psph.config.sheet`, :mod:`psph.config.pulse`: the built-in cases, which
  register themselves on import.

Reading TOML into these is :mod:`psph.config.scene`; running them is :mod:`psph.cases`.
"""

from __future__ import annotations

from psph.config import pulse, sheet  # noqa: F401 - the built-in cases register themselves
from psph.config.registry import cases, register, shortcuts

__all__ = ["cases", "register", "shortcuts"]

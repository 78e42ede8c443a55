"""The cases: what differs between problems, over one set-up, step and loop.

- :mod:`psph.cases.base`: the case protocol, the registry and :func:`run`;
- :mod:`psph.cases.sheet`: a heated sheet with effects (the laser-drilling model);
- :mod:`psph.cases.gaussian_pulse`: the 3D Gaussian-pulse benchmark.

Importing this package registers the built-in cases.
"""

from __future__ import annotations

from psph.cases import gaussian_pulse, sheet  # noqa: F401 - they register themselves
from psph.cases.base import case_class, execute, prepare, run

__all__ = ["case_class", "execute", "prepare", "run"]

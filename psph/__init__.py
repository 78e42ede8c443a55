"""psph: a parallel meshfree (SPH) solver for the thermal simulation of laser drilling.

``psph.load`` and ``psph.run`` (see :mod:`psph.api`) run scenes from Python; the
command line is ``python -m psph``.
"""

from psph.api import load, run

__all__ = ["load", "run"]

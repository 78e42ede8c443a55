"""psph: a parallel meshfree (SPH) solver for the thermal simulation of laser drilling.

``psph.load`` and ``psph.run`` (see :mod:`psph.api`) run scenes from Python; the
command line is ``python -m psph`` (or ``psph``). Importing psph is cheap and starts no
MPI: the API is loaded on first use, and mpi4py only when a communicator is made.
"""

from __future__ import annotations

__version__ = "0.2.0"

__all__ = ["load", "run", "resume", "prepare", "__version__"]


def __getattr__(name):
    if name in ("load", "run", "resume", "prepare"):
        from psph import api

        return getattr(api, name)
    raise AttributeError(f"module 'psph' has no attribute {name!r}")

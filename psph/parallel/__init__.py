"""The MPI seam: communicator, slab decomposition and halo exchange.

Only :mod:`psph.parallel.comm` (and later ``psph.io``) imports mpi4py. The numerics see
arrays of owned particles followed by ghost particles and never call MPI; a serial run
is a 1-rank run of the same code.
"""

from psph.parallel.comm import Communicator, launched, world
from psph.parallel.decomposition import SlabDecomposition, distribute_lattice
from psph.parallel.halo import Halo

__all__ = ["Communicator", "launched", "world", "SlabDecomposition", "distribute_lattice", "Halo"]

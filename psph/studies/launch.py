"""Starting ``mpirun`` from Python: the environment the tests, the benchmarks and the study
drivers give a child run. The one place in Python that sets Open MPI's variables for
running as root (``run/env.sh`` sets them for the shell).

Imports neither mpi4py nor the solver: a driver calls it before any rank exists.
"""

from __future__ import annotations

import os
import sys

# Debian's Open MPI refuses root without the first two; the third lets a 2-core machine
# run more ranks than cores (the 3- and 4-rank checks); the fourth keeps mpirun's own
# notices (MPI_ABORT, a rank's non-zero status) out of a failed run's one error line.
OPEN_MPI = {"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
            "OMPI_MCA_rmaps_base_oversubscribe": "1", "OMPI_MCA_orte_execute_quiet": "1"}
# What makes a process an MPI rank: a child started from a rank (an MPI test) must not
# inherit them, or it would try to join its parent's job.
RANK_VARIABLES = ("OMPI_COMM_WORLD_SIZE", "OMPI_COMM_WORLD_RANK", "PMI_SIZE", "PMI_RANK",
                  "PMIX_RANK", "SLURM_PROCID")


def mpi_env(base=None, **extra) -> dict:
    """``base`` (default ``os.environ``) with :data:`OPEN_MPI`, one Numba thread per rank
    (unless set), plain pytest output, no inherited rank, and ``extra`` on top."""
    env = {**(os.environ if base is None else base), **OPEN_MPI}
    env.setdefault("NUMBA_NUM_THREADS", "1")
    env.setdefault("PY_COLORS", "0")
    for name in RANK_VARIABLES:
        env.pop(name, None)
    env.update({k: str(v) for k, v in extra.items()})
    return env


def mpirun(ranks: int, *args, python: str | None = None) -> list[str]:
    """``mpirun -n RANKS PYTHON ARGS...`` (``python``: this interpreter)."""
    return ["mpirun", "-n", str(ranks), python or sys.executable, *map(str, args)]

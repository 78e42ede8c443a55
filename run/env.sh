# Environment for running psph with Debian's Open MPI as root on a small machine.
# Source it: `source run/env.sh`.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_rmaps_base_oversubscribe=1   # allow more ranks than cores
export OMPI_MCA_orte_execute_quiet=${OMPI_MCA_orte_execute_quiet:-1}  # no mpirun notices after psph's error line
export NUMBA_NUM_THREADS=${NUMBA_NUM_THREADS:-1}  # one thread per rank: ranks are the parallelism
export PY_COLORS=0                            # ranks get a pty; keep pytest output plain

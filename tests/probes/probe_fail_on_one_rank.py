"""Run by tests/test_mpi_safety.py under mpirun: fails on rank 1 only, then rank 0
enters a collective. Without the abort hook in conftest.py this would hang."""

from psph.parallel import world


def test_fails_on_rank_one_only():
    comm = world()
    assert comm.rank != 1, "deliberate failure on rank 1"
    comm.barrier()  # rank 0 waits here for rank 1, which never comes

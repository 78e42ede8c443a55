"""Run by tests/test_faults.py under ``mpirun -n 2``: ``psph.run`` of a small scene in
which one rank fails alone, while the other goes on into the next collective.

    probe_fault_in_run.py observer OUT   # an observer raises on rank 1 at step 3
    probe_fault_in_run.py hdf5 OUT       # rank 1's collective HDF5 write fails half way
    probe_fault_in_run.py agreed OUT     # every rank raises the same error (no abort)
    probe_fault_in_run.py verify OUT     # a case of `psph verify` raises on rank 1

Without the abort net each of the faults on one rank would hang forever. It prints
``reached the end`` only if ``psph.run`` returned or raised."""

import sys

import psph
from psph.io import hdf5
from psph.parallel import world

SMALL = ["domain.lx=20e-6", "domain.ly=40e-6", "domain.lz=20e-6", "time.end=10e-6",
         "effects.laser.end=10e-6"]


class RaisesOnRankOne:
    def after_step(self, sim, row):
        if sim.comm.rank == 1 and sim.step_index == 3:
            raise RuntimeError("deliberate failure of an observer on rank 1")


class RaisesEverywhere:
    def after_step(self, sim, row):
        if sim.step_index == 3:
            raise ValueError("deliberate failure of an observer on every rank")


def main(kind, out):
    comm = world()
    if kind == "verify":
        return verify()
    observers, extra = [], []
    if kind == "observer":
        observers = [RaisesOnRankOne()]
    elif kind == "agreed":
        observers = [RaisesEverywhere()]
    elif kind == "hdf5":
        extra = ["output.interval=2e-6"]
        write_rows = hdf5.write_rows

        def broken(c, dset, start, data):
            if c.rank == 1 and dset.name == "/temperature":
                raise OSError(28, "No space left on device (deliberate, half way)")
            write_rows(c, dset, start, data)

        hdf5.write_rows = broken
    scene = psph.load("laser_27k", SMALL + extra)
    try:
        psph.run(scene, out=out, observers=observers)
    except ValueError as exc:
        print(f"rank {comm.rank} raised {exc}", flush=True)
    print(f"rank {comm.rank} reached the end", flush=True)


def verify():
    """``psph verify`` with one case, which raises on rank 1 while rank 0 waits."""
    from psph.studies import suite

    def error_of(comm, dx):
        if comm.rank == 1:
            raise RuntimeError("deliberate failure of a verification case on rank 1")
        comm.barrier()
        return 0.0

    suite._cases = lambda: [("probe", "nothing", [(1.0, 1.0)], None, error_of)]
    sys.exit(suite.main([]))


if __name__ == "__main__":
    main(*sys.argv[1:3])

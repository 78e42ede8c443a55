"""The one object that owns the MPI communicator.

Everything else in psph talks to MPI through a :class:`Communicator`, so the rest of
the code never imports mpi4py, and a test can swap in a sub-communicator. mpi4py (and
with it MPI) is imported only when the first communicator is made, so ``import psph``
starts no MPI.

Every communicator keeps :attr:`Communicator.timers`: the seconds this rank spent in
point-to-point exchanges (``"halo"``) and in collectives (``"reductions"``), waits for
slower ranks included.
"""

from __future__ import annotations

import time
from collections import defaultdict

import numpy as np


def _mpi():
    from mpi4py import MPI

    return MPI


class Communicator:
    """A thin wrapper of an mpi4py communicator with the collectives psph uses."""

    def __init__(self, comm=None):
        self.mpi = MPI = _mpi()
        self.comm = MPI.COMM_WORLD if comm is None else comm
        self.rank = self.comm.Get_rank()
        self.size = self.comm.Get_size()
        self.timers = defaultdict(float)
        # a copy of the communicator for agreeing on outcomes (:meth:`settle`): its
        # collectives never match the run's, whichever a rank that failed has skipped
        self._side = self.comm.Dup() if self.size > 1 else None

    @property
    def is_root(self) -> bool:
        return self.rank == 0

    # --- reductions -----------------------------------------------------------------
    def sum(self, value):
        return self.comm.allreduce(value, op=self.mpi.SUM)

    def max(self, value):
        return self.comm.allreduce(value, op=self.mpi.MAX)

    def min(self, value):
        return self.comm.allreduce(value, op=self.mpi.MIN)

    def sum_array(self, values) -> np.ndarray:
        """Element-wise sum of a float64 vector over ranks (one Allreduce)."""
        t0 = time.perf_counter()
        values = np.ascontiguousarray(values, dtype=np.float64)
        out = np.empty_like(values)
        self.comm.Allreduce(values, out, op=self.mpi.SUM)
        self.timers["reductions"] += time.perf_counter() - t0
        return out

    def sum_and_max(self, sums, maxs) -> tuple[np.ndarray, np.ndarray]:
        """Element-wise sums of ``sums`` and maxima of ``maxs`` over ranks, in one
        collective (an Allgather, reduced locally in rank order, so every rank gets
        the same bits)."""
        t0 = time.perf_counter()
        sums = np.asarray(sums, dtype=np.float64)
        local = np.concatenate([sums, np.asarray(maxs, dtype=np.float64)])
        every = np.empty((self.size, local.size))
        self.comm.Allgather(local, every)
        self.timers["reductions"] += time.perf_counter() - t0
        return every[:, : sums.size].sum(axis=0), every[:, sums.size :].max(axis=0)

    def all(self, flag: bool) -> bool:
        """True on every rank when ``flag`` is true on every rank."""
        return bool(self.comm.allreduce(bool(flag), op=self.mpi.LAND))

    def any(self, flag: bool) -> bool:
        return bool(self.comm.allreduce(bool(flag), op=self.mpi.LOR))

    def bcast(self, obj, root=0):
        return self.comm.bcast(obj, root=root)

    def gather(self, obj, root=0):
        return self.comm.gather(obj, root=root)

    def allgather(self, obj):
        return self.comm.allgather(obj)

    def barrier(self):
        self.comm.Barrier()

    def abort(self, code=1):
        self.comm.Abort(code)

    def channel(self) -> Communicator:
        """A new communicator over the same ranks (collective), whose collectives never
        match this one's: the abort net meets there (:mod:`psph.parallel.abort`)."""
        return Communicator(self.comm.Dup())

    def free(self) -> None:
        """Release a communicator made by :meth:`channel` (collective)."""
        for c in (self._side, self.comm):
            if c is not None and c != self.mpi.COMM_WORLD:
                c.Free()
        self._side = None

    def settle(self, problem, timeout=None, code=1):
        """Agree on an outcome (collective): every rank passes its ``problem`` (None: all
        went well) and gets ``[(rank, code, problem), ...]`` of the ranks that had one,
        lowest rank first (``[]``: none had).

        It runs on a copy of the communicator, so a rank that failed before a collective
        the others are in does not meet them there by mistake. A rank with a problem
        waits at most ``timeout`` seconds for the others and then gets None: some rank
        is stuck elsewhere (in a collective write it skipped, say) and only an abort
        ends the run. A rank without one waits as long as it takes: the others are
        either on their way or will abort."""
        if self.size == 1:
            return [(0, code, problem)] if problem is not None else []
        comm = self._side if self._side is not None else self.comm
        flag = np.array([1 if problem is not None else 0], dtype=np.int64)
        anyone = np.zeros(1, dtype=np.int64)
        t0 = time.perf_counter()
        request = comm.Iallreduce(flag, anyone, op=self.mpi.MAX)
        if problem is None or timeout is None:
            request.Wait()
        elif not _wait(request, timeout):
            return None
        self.timers["reductions"] += time.perf_counter() - t0
        if not anyone[0]:
            return []
        every = comm.allgather((self.rank, code, problem) if problem is not None else None)
        return [e for e in every if e is not None]

    def gather_by_gid(self, gid, values, root=0):
        """Gather owned ``values`` from every rank to ``root``, sorted by global id.

        Returns ``(gid, values)`` on ``root`` and ``(None, None)`` elsewhere.
        """
        parts = self.comm.gather((np.asarray(gid), np.asarray(values)), root=root)
        if self.rank != root:
            return None, None
        all_gid = np.concatenate([p[0] for p in parts])
        all_values = np.concatenate([p[1] for p in parts])
        order = np.argsort(all_gid, kind="stable")
        return all_gid[order], all_values[order]

    # --- point-to-point, for the halo ---------------------------------------------------
    def exchange(self, sends: dict, recvs: dict, tag=17):
        """Post receives into ``recvs[peer]`` and sends of ``sends[peer]``; wait for all.

        Buffers are contiguous numpy arrays; messages between two ranks keep their order.
        """
        t0 = time.perf_counter()
        requests = [self.comm.Irecv(buf, source=peer, tag=tag) for peer, buf in recvs.items()]
        requests += [self.comm.Isend(buf, dest=peer, tag=tag) for peer, buf in sends.items()]
        self.mpi.Request.Waitall(requests)
        self.timers["halo"] += time.perf_counter() - t0

    def split(self, color, key=None):
        """A sub-communicator (for tests that run on part of the world)."""
        return Communicator(self.comm.Split(color, self.rank if key is None else key))

    def ranks_per_node(self) -> int:
        """The most ranks of this communicator that share one node's memory (collective)."""
        node = self.comm.Split_type(self.mpi.COMM_TYPE_SHARED)
        try:
            return self.max(node.Get_size())
        finally:
            node.Free()


def _wait(request, timeout: float) -> bool:
    """Wait for ``request`` at most ``timeout`` seconds (whether it completed)."""
    deadline = time.monotonic() + timeout
    spins = 0
    while not request.Test():
        if time.monotonic() > deadline:
            return False
        spins += 1
        if spins > 1000:  # a short spin first: the others are usually about to arrive
            time.sleep(0.001)
    return True


_WORLD = None

LAUNCHER_VARIABLES = ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMI_RANK", "PMIX_RANK",
                      "SLURM_PROCID", "MPI_LOCALNRANKS")
"""Environment variables that MPI launchers (Open MPI, MPICH/Hydra, PMIx, Slurm) set."""


def launched() -> bool:
    """Whether this process was started by an MPI launcher (and may have peers). A
    process that was not is a world of one: it can report bad input without starting
    MPI. (Misjudged, every rank would report the same error itself: no hang.)"""
    import os

    return any(v in os.environ for v in LAUNCHER_VARIABLES)


def world() -> Communicator:
    """The communicator of all ranks (created once)."""
    global _WORLD
    if _WORLD is None:
        _WORLD = Communicator()
    return _WORLD

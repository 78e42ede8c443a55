"""The disk: free space, what a run will need, and writes whose outcome every rank agrees
on, so that a full disk (or any failed write) ends every rank together.

- :func:`write`: a write that the root rank makes for all (``summary.json``, the
  output directory, ``fields.xdmf``, a checkpoint's ``state.json``), or that every rank
  makes for itself (its checkpoint file). Its outcome, ok or the error, is shared by a
  collective before anyone goes on, and every rank raises the same
  :class:`~psph.errors.OutputError`, which names the rank, the path, the cause and the
  free space there. A ``cleanup`` removes what the failed write left (a ``.tmp``).
- :func:`ensure_room`: before a collective write (an HDF5 snapshot, which cannot be
  abandoned half way without hanging the ranks still in it), every rank compares the
  free space it sees with the write's known size, and all agree on go or no-go; a write
  that cannot fit is never started.
- :class:`Item` and :func:`check_need`: before the loop, the disk a run will need
  (snapshots, checkpoints, fields, each with its count), against the free space; a run
  that cannot fit is refused with a :class:`~psph.errors.SetupError` (exit status 2)
  unless ``output.check_disk = false``.

For tests only, :data:`FAULT_VARIABLE` makes a named write site see a full disk:
``PSPH_TEST_ENOSPC="checkpoint@1,snapshot:4"`` fails the checkpoint files of rank 1, and
the snapshots from step 4 on, on every rank (``SITE[:FROM_STEP][@RANK]``, comma
separated). The sites: output, diagnostics, snapshot, xdmf, checkpoint, state, fields,
summary, failure, json.
"""

from __future__ import annotations

import errno
import os
import shutil
from dataclasses import dataclass
from pathlib import Path

from psph.errors import EXIT_OUTPUT, OutputError, SetupError
from psph.parallel.abort import alone, end

FAULT_VARIABLE = "PSPH_TEST_ENOSPC"

MARGIN = 256 << 10
"""Bytes kept free beyond a collective write's known size (its metadata, the file
system's blocks), with :data:`SLACK`."""
SLACK = 1.02

SETTLE_TIMEOUT = 15.0
"""Seconds a rank whose write failed waits for the others to agree on it; after that
they are stuck (in a collective write this rank left) and the abort net ends them."""


def existing(path) -> Path:
    """``path`` or its nearest parent that exists (where the free space is measured)."""
    p = Path(path).absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def free_bytes(path) -> int:
    """Free bytes (for this user) on the file system that holds ``path``."""
    return int(shutil.disk_usage(existing(path)).free)


def size(n: float) -> str:
    """``n`` bytes for a person: ``512 B``, ``3.1 kB``, ``1.42 MB``, ``12.5 GB``."""
    n = float(n)
    for unit, scale in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if abs(n) >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{int(n)} B"


def injected(site: str | None, rank: int, step=None) -> bool:
    """Whether :data:`FAULT_VARIABLE` makes ``site`` on ``rank`` (at ``step``) see a full
    disk (tests only)."""
    spec = os.environ.get(FAULT_VARIABLE, "")
    if not spec or site is None:
        return False
    for item in spec.split(","):
        name, _, who = item.strip().partition("@")
        name, _, first = name.partition(":")
        if name != site or (who and int(who) != rank):
            continue
        if first and (step is None or step < int(first)):
            continue
        return True
    return False


def describe(exc: BaseException, path) -> str:
    """The problem of a failed write of ``path``: the cause and the free space there."""
    cause = getattr(exc, "strerror", None) or " ".join(str(exc).split()) or type(exc).__name__
    return f"cannot write {path}: {cause} ({size(free_bytes(path))} free there)"


def settle(comm, problem: str | None, cleanup=None) -> None:
    """Agree on this rank's ``problem`` (None: its write went well) with the others
    (collective); raise :class:`OutputError` on every rank if any had one, after the
    root rank ran ``cleanup`` (or this rank, when the others never came)."""
    met = comm.settle(problem, SETTLE_TIMEOUT if problem else None, EXIT_OUTPUT)
    if met is None:
        if cleanup is not None:
            cleanup()
        raise alone(OutputError(f"rank {comm.rank}: {problem}"))
    if met:
        if cleanup is not None and comm.is_root:
            cleanup()
        rank, _, first = met[0]
        raise OutputError(f"rank {rank}: {first}")


def meet(comm, problem: str | None, cleanup=None) -> list:
    """Agree on ``problem`` inside a collective write (collective): the ranks' problems
    (``[]``: none). A rank whose problem the others do not come to agree on (they wait
    in the write it left) runs ``cleanup`` and ends every rank at once: unwinding would
    hang it too (closing an MPI-IO file is collective)."""
    met = comm.settle(problem, SETTLE_TIMEOUT if problem else None, EXIT_OUTPUT)
    if met is None:
        if cleanup is not None:
            cleanup()
        end(comm, f"rank {comm.rank}: {problem}", EXIT_OUTPUT)
    return met


def write(comm, site: str | None, path, writer, *, every_rank=False, cleanup=None,
          step=None) -> None:
    """Run ``writer()`` on the root rank (or on every rank: ``every_rank``) and agree on
    its outcome (collective): :class:`OutputError` on every rank if it failed anywhere.
    ``path`` is what the message names; ``site`` and ``step`` serve the test hook."""
    problem = None
    if every_rank or comm.is_root:
        try:
            if injected(site, comm.rank, step):
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
            writer()
        except OSError as exc:
            problem = describe(exc, path)
    settle(comm, problem, cleanup)


def ensure_room(comm, site: str | None, path, need: int, step=None) -> None:
    """Go or no-go for a collective write of ``need`` bytes to ``path`` (collective):
    every rank checks the free space it sees; :class:`OutputError` on every rank if any
    sees too little. The write is then never started."""
    free = 0 if injected(site, comm.rank, step) else free_bytes(path)
    wanted = int(need * SLACK) + MARGIN
    problem = None if free >= wanted else (
        f"no room for {path}: it needs {size(wanted)} and {size(free)} is free there")
    settle(comm, problem)


@dataclass(frozen=True)
class Item:
    """A kind of file a run will write: ``count`` of them, ``each`` bytes, at most
    ``at_once`` of them on the disk at a time (None: all)."""

    what: str
    count: int
    each: int
    at_once: int | None = None

    @property
    def peak(self) -> int:
        kept = self.count if self.at_once is None else min(self.count, self.at_once)
        return kept * self.each

    def describe(self) -> str:
        plural = self.what if self.count == 1 else self.what + "s"
        kept = (f" ({self.at_once} on disk at once)"
                if self.at_once is not None and self.count > self.at_once else "")
        return f"{self.count} {plural} of {size(self.each)}{kept}"


def check_need(comm, directory, items, check: bool = True) -> str:
    """The line that states the disk a run writing into ``directory`` will need (the
    ``items``), against the free space there (collective: the root's view). Raises
    :class:`SetupError` on every rank when it cannot fit and ``check`` is on."""
    items = [i for i in items if i is not None and i.count > 0]
    need = sum(i.peak for i in items)
    free = comm.bcast(free_bytes(directory) if comm.is_root else None)
    listed = ", ".join(i.describe() for i in items) or "nothing"
    line = (f"disk: {listed}; about {size(need)} in {directory}, {size(free)} free there")
    if check and need > free:
        raise SetupError(
            f"output.dir = {str(directory)!r} needs about {size(need)} ({listed}) and "
            f"{size(free)} is free there: free some space, write less (output.interval, "
            f"output.checkpoint_every, output.fields) or set output.check_disk = false")
    return line

"""The result files of a run, written by the root rank: ``summary.json``,
``fields.npz``, ``failure.json`` and ``fields_at_failure.npz`` (each written to a
``.tmp`` and renamed, so a failed write leaves neither a partial file nor a ``.tmp``;
the ranks agree on the outcome through :func:`psph.io.disk.write`); and the peak memory
of every rank, which the summary reports."""

from __future__ import annotations

import json
import os
import resource
import tempfile
from pathlib import Path

import numpy as np

from psph.io import disk


class OutputDirectory:
    """Observer, first of a run's: creates the output directory when the run starts (not
    before: bad input leaves nothing behind) and writes ``files`` (name -> JSON data)."""

    def __init__(self, directory, comm, files: dict):
        self.directory = Path(directory)
        self.comm = comm
        self.files = files

    def start(self, sim):
        def create():
            self.directory.mkdir(parents=True, exist_ok=True)
            for name, data in self.files.items():
                write_json(self.directory / name, data)

        # agreed: the directory exists on every rank's view before any writes
        disk.write(self.comm, "output", self.directory, create)


def write_json(path, data) -> None:
    text = json.dumps(data, indent=2, default=float)
    _atomic(path, lambda f: f.write(text.encode()))


def write_fields(path, fields: dict) -> None:
    _atomic(path, lambda f: np.savez(f, **fields))


def _atomic(path, write) -> None:
    """``write(file)`` into ``path.tmp``, renamed to ``path`` when complete; nothing is
    left of a write that fails."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    try:
        with open(tmp, "wb") as f:
            write(f)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def peak_memory(comm) -> dict:
    """Peak resident memory of every rank so far, in GB, and their sum (collective)."""
    kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB on Linux
    ranks = comm.allgather(kib * 1024 / 1e9)
    return {"peak_rss_gb": [round(r, 3) for r in ranks], "total_gb": round(sum(ranks), 3)}


def check_output_dir(path: str) -> str | None:
    """Why ``output.dir = path`` cannot be written, or None if it can (creates nothing)."""
    if not path:
        return None
    p = Path(path).absolute()
    if p.exists() and not p.is_dir():
        return f"output.dir = {path!r} exists and is not a directory"
    parent = p
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        return f"output.dir = {path!r} cannot be created: {str(parent)!r} is not a directory"
    try:  # the only reliable test, also for root: write a probe file and remove it
        fd, probe = tempfile.mkstemp(prefix=".psph-probe-", dir=parent)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        return (f"output.dir = {path!r} cannot be written: {str(parent)!r} is not writable "
                f"({exc.strerror})")
    return None

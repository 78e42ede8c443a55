"""Collective HDF5 snapshots of a sheet run, written with h5py's ``mpio`` driver.

One file per output time, ``fields/step_NNNNNN.h5``: every rank writes its own live
particles into one contiguous block of rows (rank order), with

- ``position`` (N, 3), ``temperature`` (N,), ``label`` (N,), ``rank`` (N,), ``gid`` (N,),
  ``connectivity`` (N, 1) (the row index, for XDMF's Polyvertex topology);
- with ``output.all_particles = true``, every particle, removed ones included, in the
  same order in every snapshot, and ``live`` (N,) (1: live, 0: removed), so readers
  that take the points of the first snapshot only (meshio's ``TimeSeriesReader``) get
  point data that matches them;
- ``removed/gid``, ``removed/position``, ``removed/time``: every particle removed so far;
- attributes ``time``, ``step``, ``particles``, ``removed``.

Two pitfalls of collective writes are handled here (``environment.md``):

- a rank with nothing to write (its slab can melt away) still takes part in every
  collective call, with an empty selection through the low-level API, because a
  zero-length write through the high-level API can hang (h5py issue 965);
- one MPI-IO call moves at most ``MAX_BYTES_PER_CALL`` bytes per rank (MPI-IO counts
  are 32-bit: 2 GB), so large blocks go in several calls, the same number on every rank.

A collective write that fails half way can leave ranks waiting in it, so none is
started that cannot fit: before each file the ranks agree that the free space they see
holds its known size (:func:`psph.io.disk.ensure_room`). A write that fails all the
same is agreed on after it (its partial file removed); a rank that cannot agree, because
another is stuck in the write, ends the run through the abort net.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np

from psph.io import disk

MAX_BYTES_PER_CALL = 1 << 30


def snapshot_path(directory, step: int) -> Path:
    return Path(directory) / "fields" / f"step_{step:06d}.h5"


def write_snapshot(path, comm, attrs: dict, particles: dict, removed: dict) -> dict:
    """Write one snapshot to ``path`` (collective): ``attrs`` (the same on every rank),
    the owned ``particles`` of this rank (``position``, ``temperature``, ``label``,
    ``gid``, and optionally ``live``) and the ``removed`` ones (``gid``, ``position``,
    ``time``). Each rank's rows go after the lower ranks'; a ``rank`` and a
    ``connectivity`` dataset (for XDMF's Polyvertex topology) are added.

    Returns ``{"path", "particles", "removed", **attrs}`` (the same on every rank).
    """
    n_mine = len(particles["gid"])
    n_gone = len(removed["gid"])
    counts = np.array(comm.allgather((n_mine, n_gone)), dtype=np.int64)
    start = int(counts[: comm.rank, 0].sum())
    gone_start = int(counts[: comm.rank, 1].sum())
    total, total_gone = (int(v) for v in counts.sum(axis=0))
    path = Path(path)
    disk.write(comm, None, path.parent, lambda: path.parent.mkdir(parents=True, exist_ok=True))
    blocks = {name: (values, total, start) for name, values in particles.items()}
    blocks["rank"] = (np.full(n_mine, comm.rank, dtype=np.int32), total, start)
    blocks["connectivity"] = (np.arange(start, start + n_mine, dtype=np.int64).reshape(-1, 1),
                              total, start)
    for name, values in removed.items():
        blocks[f"removed/{name}"] = (values, total_gone, gone_start)
    summary = {**attrs, "particles": total, "removed": total_gone}
    disk.ensure_room(comm, "snapshot", path, file_bytes(blocks), step=attrs.get("step"))
    f, problem = None, None
    try:
        f = h5py.File(path, "w", driver="mpio", comm=comm.comm)
        for key, value in summary.items():
            f.attrs[key] = value
        for name, (data, rows, first) in blocks.items():
            data = np.ascontiguousarray(data)
            dset = f.create_dataset(name, shape=(rows,) + data.shape[1:], dtype=data.dtype)
            write_rows(comm, dset, first, data)
    except (OSError, RuntimeError) as exc:  # h5py's I/O errors
        problem = disk.describe(exc, path)
    def remove():
        path.unlink(missing_ok=True)

    disk.meet(comm, problem, remove)  # (a rank that failed alone, half way, ends every rank)
    if f is not None:
        try:
            f.close()  # collective: every rank is here
        except (OSError, RuntimeError) as exc:
            problem = problem or disk.describe(exc, path)
    disk.settle(comm, problem, cleanup=remove)
    return {"path": str(path), **summary}


DATASET_BYTES = 4096
"""A dataset's metadata in a snapshot, about (its header and attributes)."""


def file_bytes(blocks: dict) -> int:
    """The size of a snapshot of ``blocks`` (name -> (this rank's rows, total rows,
    start)), about: the same on every rank (the total rows, this rank's row size)."""
    total = 0
    for data, rows, _ in blocks.values():
        data = np.asarray(data)
        total += rows * data.itemsize * int(np.prod(data.shape[1:], dtype=np.int64))
    return total + DATASET_BYTES * (len(blocks) + 1)


def write_rows(comm, dset, start: int, data: np.ndarray):
    """Collectively write ``data`` into rows ``start:start + len(data)`` of ``dset``.

    Every rank makes the same number of calls; a rank whose share is exhausted (or
    empty) selects nothing in the file and in memory.
    """
    row_bytes = max(1, data.itemsize * int(np.prod(data.shape[1:], dtype=np.int64)))
    rows_per_call = max(1, MAX_BYTES_PER_CALL // row_bytes)
    calls = comm.max(-(-len(data) // rows_per_call))
    dxpl = h5py.h5p.create(h5py.h5p.DATASET_XFER)
    dxpl.set_dxpl_mpio(h5py.h5fd.MPIO_COLLECTIVE)
    for call in range(calls):
        lo = call * rows_per_call
        hi = min(len(data), lo + rows_per_call)
        fspace = dset.id.get_space()
        if hi > lo:
            block = np.ascontiguousarray(data[lo:hi])
            count = (hi - lo,) + data.shape[1:]
            fspace.select_hyperslab((start + lo,) + (0,) * (data.ndim - 1), count)
            mspace = h5py.h5s.create_simple(count)
        else:
            block = np.empty((1,) + data.shape[1:], dtype=data.dtype)
            fspace.select_none()
            mspace = h5py.h5s.create_simple(block.shape)
            mspace.select_none()
        dset.id.write(mspace, fspace, block, dxpl=dxpl)


def read_snapshot(path) -> dict:
    """A snapshot's datasets and attributes (serial read), sorted by global id; the
    removed particles' datasets are under ``"removed_particles"``."""
    with h5py.File(path, "r") as f:
        out = {k: f[k][()] for k in ("position", "temperature", "label", "rank", "gid", "live")
               if k in f}
        removed = {k: f["removed"][k][()] for k in ("gid", "position", "time")}
        attrs = dict(f.attrs)
    order = np.argsort(out["gid"], kind="stable")
    out = {k: v[order] for k, v in out.items()}
    order = np.argsort(removed["gid"], kind="stable")
    out["removed_particles"] = {k: v[order] for k, v in removed.items()}
    out.update(attrs)  # time, step, particles, removed (counts)
    return out

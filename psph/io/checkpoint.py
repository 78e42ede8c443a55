"""Checkpoints that survive a kill at any moment, and the restart.

A checkpoint is a directory ``checkpoints/step_NNNNNN/`` with one ``rank_R.npz`` per
rank and ``state.json``. What goes in is whatever the run's *components* hand over:
the simulation (its state variable, step, ledger and stability record), the case (the
sheet's labels, ...), every effect and every observer with a ``key`` (the time series,
the snapshot list), each through its ``state()``: numpy arrays over the owned
particles go into the rank's file, plain values (the same on every rank) into
``state.json``, with the scene. Nothing here knows an effect by name.

It is written as ``step_NNNNNN.tmp`` and renamed only when complete; then
``checkpoints/latest`` (a one-line file, replaced atomically) is pointed at it and
older checkpoints are removed. A kill at any moment therefore leaves ``latest`` naming
a complete checkpoint. Every step of the write is agreed on by the ranks
(:func:`psph.io.disk.write`): when a file cannot be written (a full disk), the ``.tmp``
directory is removed, ``latest`` stays on the last complete checkpoint and every rank
raises the same :class:`~psph.errors.OutputError`.

The assembled operator is not stored: on restart it is assembled afresh and the case
rebuilds the rows that lost a neighbour to removal, which gives the same weights bit
for bit.

A restart may use another number of ranks (a job requeued onto other nodes): every
per-particle array is keyed by the particles' global ids (``simulation.gid``, written
by every rank), so each rank of the new run reads the files whose ids it owns and picks
its particles' values out of them (:func:`_redistributed`). On the same ranks it reads
its own file only, and the run goes on bit for bit; on another number the fields go on
bit for bit too (a particle's update reads only its own row), and the global sums of
the series (the ledger, the removed volume) add over ranks in another order (round-off).
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np

from psph.errors import SetupError
from psph.io import disk

FORMAT = 2


def checkpoint_dir(out_dir) -> Path:
    return Path(out_dir) / "checkpoints"


def components(sim, case, observers) -> dict:
    """The stateful parts of a run, in the order they are restored."""
    out = {"simulation": sim, "case": case}
    for effect in sim.effects:
        out[f"effect.{effect.name}"] = effect
    for observer in observers:
        if getattr(observer, "key", None) and hasattr(observer, "state"):
            out[f"observer.{observer.key}"] = observer
    return out


def write_checkpoint(out_dir, comm, step: int, parts: dict, header: dict) -> Path:
    """Write a checkpoint of ``parts`` (name -> component) after step ``step``
    (collective). ``header`` (the scene, the case's name) goes into ``state.json``."""
    base = checkpoint_dir(out_dir)
    name = f"step_{step:06d}"
    tmp = base / (name + ".tmp")
    final = base / name
    pointer = base / "latest.tmp"

    def fresh():
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir(parents=True)

    def cleanup():
        shutil.rmtree(tmp, ignore_errors=True)
        pointer.unlink(missing_ok=True)

    disk.write(comm, None, tmp, fresh, cleanup=cleanup)
    arrays, plain = split_state(parts)
    mine = tmp / f"rank_{comm.rank}.npz"
    disk.write(comm, "checkpoint", mine, lambda: _save(mine, arrays), every_rank=True,
               cleanup=cleanup, step=step)
    particles = comm.sum(int(arrays[GID].shape[0])) if GID in arrays else None

    def complete():
        state = {"format": FORMAT, "ranks": comm.size, "particles": particles, "step": step,
                 **header, "components": plain}
        (tmp / "state.json").write_text(json.dumps(state, default=float))
        shutil.rmtree(final, ignore_errors=True)
        os.replace(tmp, final)
        pointer.write_text(name + "\n")
        os.replace(pointer, base / "latest")
        for old in base.glob("step_*"):
            if old.name != name:
                shutil.rmtree(old, ignore_errors=True)

    disk.write(comm, "state", tmp / "state.json", complete, cleanup=cleanup, step=step)
    return final


def split_state(parts: dict) -> tuple[dict, dict]:
    """The arrays (``part.key`` -> this rank's array) and the plain values (part -> key
    -> value) of the components' states."""
    arrays, plain = {}, {}
    for part, component in parts.items():
        plain[part] = {}
        for key, value in component.state().items():
            if isinstance(value, np.ndarray):
                arrays[f"{part}.{key}"] = value
            else:
                plain[part][key] = value
    return arrays, plain


def _save(path, arrays: dict) -> None:
    with open(path, "wb") as f:
        np.savez(f, **arrays)


def latest_checkpoint(out_dir) -> Path | None:
    pointer = checkpoint_dir(out_dir) / "latest"
    if not pointer.is_file():
        return None
    return checkpoint_dir(out_dir) / pointer.read_text().strip()


def read_state(path) -> dict:
    """``state.json`` of a checkpoint; :class:`SetupError` if it is missing or unreadable."""
    try:
        state = json.loads((Path(path) / "state.json").read_text())
    except (OSError, ValueError) as exc:
        raise SetupError(f"checkpoint {str(path)!r} cannot be read: {exc}") from None
    if not isinstance(state, dict) or state.get("format") != FORMAT:
        raise SetupError(f"checkpoint {str(path)!r} has format "
                         f"{state.get('format') if isinstance(state, dict) else None!r}; this "
                         f"psph reads format {FORMAT}")
    return state


GID = "simulation.gid"
"""The key of the owned particles' global ids in every rank's file."""


def restore(path, comm, parts: dict, state: dict) -> None:
    """Put ``parts`` (freshly set up from the checkpoint's scene) into the checkpoint's
    state, in their order (collective), on any number of ranks.

    Everything that can fail is checked first, on every rank, and the ranks agree on
    the outcome before any part is restored (restoring exchanges halos): a checkpoint
    that one rank cannot read, or that does not hold this scene's particles, raises the
    same :class:`SetupError` on every rank."""
    pieces, problem = {}, None
    sim = parts["simulation"]
    gid = sim.particles.gid[: sim.particles.n_owned]
    total = comm.sum(int(gid.shape[0]))
    written = state.get("particles") or total  # (checkpoints before the count: the ids)
    if written != total:
        problem = (f"checkpoint {str(path)!r} holds {written} particles; this scene has "
                   f"{total}: it is not this scene's checkpoint")
    else:
        try:
            if state["ranks"] == comm.size:
                with np.load(Path(path) / f"rank_{comm.rank}.npz") as data:
                    arrays = {key: data[key] for key in data.files}
                if not np.array_equal(arrays.get(GID), gid):  # another decomposition
                    arrays = _redistributed(path, state["ranks"], gid)
            else:
                arrays = _redistributed(path, state["ranks"], gid)
            for part, component in parts.items():
                mine = dict(state["components"].get(part, {}))
                prefix = part + "."
                mine.update({k[len(prefix):]: v for k, v in arrays.items()
                             if k.startswith(prefix)})
                pieces[part] = mine
                verify = getattr(component, "verify", None)
                problem = problem or (verify(mine) if verify is not None else None)
        except (OSError, ValueError, KeyError) as exc:
            problem = f"checkpoint {str(path)!r} cannot be read on rank {comm.rank}: {exc}"
    problems = [p for p in comm.allgather(problem) if p]
    if problems:
        raise SetupError(problems[0])
    for part, component in parts.items():
        component.restore(pieces[part])


def _redistributed(path, ranks: int, gid) -> dict:
    """This rank's arrays, for the owned particles ``gid``, out of the ``ranks`` files
    of the checkpoint ``path`` (each file's arrays are over its ``simulation.gid``).
    Raises ``ValueError`` if a particle is in no file or an array is not per particle."""
    order = np.argsort(gid, kind="stable")
    wanted = gid[order]
    arrays, found = {}, np.zeros(gid.shape[0], dtype=np.bool_)
    for r in range(ranks):
        with np.load(Path(path) / f"rank_{r}.npz") as data:
            theirs = data[GID]
            at = np.searchsorted(wanted, theirs)
            at[at == wanted.shape[0]] = 0
            hit = wanted[at] == theirs  # their particles that this rank owns
            if not hit.any():
                continue
            mine = order[at[hit]]  # where they go among the owned particles
            found[mine] = True
            for key in data.files:
                values = data[key]
                if values.shape[:1] != theirs.shape:
                    raise ValueError(f"{key!r} in rank_{r}.npz is not an array over its "
                                     f"particles, so it cannot go to another rank count")
                if key not in arrays:
                    arrays[key] = np.zeros((gid.shape[0],) + values.shape[1:], values.dtype)
                arrays[key][mine] = values[hit]
    if not found.all():
        raise ValueError(f"{int(np.count_nonzero(~found))} of this rank's particles (global "
                         f"id {int(gid[np.flatnonzero(~found)[0]])}, ...) are in none of the "
                         f"checkpoint's {ranks} files: it is not this scene's checkpoint")
    return arrays


class Checkpoints:
    """Observer: a checkpoint every ``every`` steps (not after the last), of the run's
    components (:func:`components`, handed over by :meth:`bind` once all exist)."""

    def __init__(self, out_dir, comm, every: int, header: dict):
        self.out_dir = out_dir
        self.comm = comm
        self.every = int(every)
        self.header = header
        self.parts = {}

    def bind(self, parts: dict) -> None:
        self.parts = parts

    def after_step(self, sim, row):
        if self.every and sim.step_index % self.every == 0 and sim.step_index < sim.steps:
            write_checkpoint(self.out_dir, self.comm, sim.step_index, self.parts, self.header)

    def planned(self, sim) -> int:
        """How many checkpoints the run will still write from its current step."""
        if not self.every or sim.steps <= sim.step_index + 1:
            return 0
        return (sim.steps - 1) // self.every - sim.step_index // self.every

    def disk_need(self, sim) -> disk.Item:
        """The checkpoints still to come (collective), each of this one's arrays and a
        ``state.json`` that holds up to a row of the series a step; two are on disk while
        a new one is written."""
        arrays, _ = split_state(self.parts)
        local = sum(a.nbytes for a in arrays.values()) + 1024 * len(arrays)
        plain = 8192 + ROW_BYTES * sim.steps
        return disk.Item("checkpoint", self.planned(sim), self.comm.sum(local) + plain,
                         at_once=2)


ROW_BYTES = 900
"""A diagnostics row in ``state.json``, about (21 keys and values)."""

"""Checkpoints of a sheet run that survive a kill at any moment, and the restart.

A checkpoint is a directory ``checkpoints/step_NNNNNN/`` with one ``rank_R.npz`` per
rank (its owned fields, labels, removal times and truncated-row flags) and
``state.json`` (the scene, the step, the energy ledger, the extremes, the stability
record, the diagnostics rows so far, the snapshot list). It is written as
``step_NNNNNN.tmp`` and renamed only when complete; then ``checkpoints/latest`` (a
one-line file, replaced atomically) is pointed at it and older checkpoints are removed.
A kill at any moment therefore leaves ``latest`` naming a complete checkpoint.

The assembled operator is not stored: on restart it is assembled afresh and every row
that has lost a neighbour to removal is rebuilt over its live neighbours, which gives
the same weights bit for bit (a rebuilt row depends only on its live neighbours, in
global-id order, and on its flags). A restart must use the same number of ranks.
"""

from __future__ import annotations

import json
import os
import shutil
from dataclasses import asdict
from pathlib import Path

import numpy as np

from psph import labels

FORMAT = 1


def checkpoint_dir(out_dir) -> Path:
    return Path(out_dir) / "checkpoints"


def write_checkpoint(out_dir, sim, rows, snapshots) -> Path:
    """Write a checkpoint of ``sim`` after its current step (collective)."""
    comm = sim.comm
    base = checkpoint_dir(out_dir)
    name = f"step_{sim.step_index:06d}"
    tmp = base / (name + ".tmp")
    final = base / name
    if comm.is_root:
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir(parents=True)
    comm.barrier()
    n = sim.particles.n_owned
    removal = next((e for e in sim.updates if e.name == "removal"), None)
    np.savez(tmp / f"rank_{comm.rank}.npz", gid=sim.particles.gid[:n], field=sim.field[:n],
             label=sim.label[:n], removed_time=sim.removed_time,
             removed_temperature=sim.removed_temperature,
             truncated=removal.truncated if removal is not None else np.zeros(n, bool))
    comm.barrier()
    if comm.is_root:
        state = {
            "format": FORMAT, "ranks": comm.size, "step": sim.step_index,
            "scene": asdict(sim.config), "ledger": asdict(sim.ledger),
            "penetration_time": sim.penetration_time, "extremes": sim.extremes,
            "stability": sim.stability, "rows": rows,
            "snapshots": None if snapshots is None else {
                "written": snapshots.written, "next_time": snapshots.next_time},
        }
        (tmp / "state.json").write_text(json.dumps(state, default=float))
        shutil.rmtree(final, ignore_errors=True)
        os.replace(tmp, final)
        pointer = base / "latest.tmp"
        pointer.write_text(name + "\n")
        os.replace(pointer, base / "latest")
        for old in base.glob("step_*"):
            if old.name != name:
                shutil.rmtree(old, ignore_errors=True)
    comm.barrier()
    return final


def latest_checkpoint(out_dir) -> Path | None:
    pointer = checkpoint_dir(out_dir) / "latest"
    if not pointer.exists():
        return None
    return checkpoint_dir(out_dir) / pointer.read_text().strip()


def read_state(path) -> dict:
    return json.loads((Path(path) / "state.json").read_text())


def restore(sim, path, state) -> None:
    """Put ``sim`` (freshly set up from the checkpoint's scene) into the checkpoint's state."""
    comm = sim.comm
    if state["ranks"] != comm.size:
        raise ValueError(f"checkpoint {path} was written on {state['ranks']} ranks; restart "
                         f"it on the same number (this run has {comm.size})")
    data = np.load(Path(path) / f"rank_{comm.rank}.npz")
    n = sim.particles.n_owned
    if not np.array_equal(data["gid"], sim.particles.gid[:n]):
        raise ValueError(f"checkpoint {path} does not match this decomposition")
    sim.field[:n] = data["field"]
    sim.label[:n] = data["label"]
    sim.removed_time[:] = data["removed_time"]
    sim.removed_temperature[:] = data["removed_temperature"]
    sim.halo.update(sim.label)
    sim.halo.update(sim.field)
    removal = next((e for e in sim.updates if e.name == "removal"), None)
    if removal is not None:
        removal.truncated[:] = data["truncated"]
    op = sim.operator
    alive = sim.label != labels.REMOVED
    lost = _rows_with_dead_neighbours(op, alive)
    rows = np.flatnonzero(lost | ~alive[:n])
    if removal is not None:
        removal.labels_changed()
    op.rebuild_rows(rows, sim.particles.positions, sim.particles.volume, alive,
                    sim.surface_flags(rows, removal.truncated if removal is not None else None))
    sim.step_index = int(state["step"])
    sim.t = sim.step_index * sim.dt
    ledger = state["ledger"]
    sim.ledger.absorbed, sim.ledger.lost, sim.ledger.removed = (
        ledger["absorbed"], ledger["lost"], ledger["removed"])
    sim.penetration_time = float(state["penetration_time"])
    sim.extremes.update(state["extremes"])
    sim.stability.update(state["stability"])
    for source in sim.sources:
        source.refresh()


def _rows_with_dead_neighbours(op, alive) -> np.ndarray:
    """Rows (owned) with at least one column that is no longer alive."""
    slots, owner = op.entries()
    out = np.zeros(op.n_rows, dtype=np.bool_)
    out[owner[~alive[op.col[slots]]]] = True
    return out

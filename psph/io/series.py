"""When to write snapshots, and the XDMF file that lists them."""

from __future__ import annotations

from pathlib import Path

from psph.io.hdf5 import snapshot_path, write_snapshot
from psph.io.xdmf import write_xdmf


class SnapshotSeries:
    """Snapshots at the start, at the first step on or after each multiple of
    ``interval``, and at the last step; ``fields.xdmf`` is rewritten after each.

    ``data(sim)`` returns what to write: ``(particles, removed)``, dicts of this rank's
    arrays (see :func:`psph.io.hdf5.write_snapshot`). An observer of the driver loop
    (:mod:`psph.stepping.driver`), carried through checkpoints.
    """

    key = "snapshots"

    def __init__(self, directory, comm, interval: float, data):
        self.directory = Path(directory)
        self.comm = comm
        self.interval = float(interval)
        self.data = data
        self.next_time = 0.0
        self.written: list[dict] = []
        self._restored = False

    def start(self, sim):
        if not self._restored:
            self.after_step(sim)

    def after_step(self, sim, row=None):
        """Write a snapshot if one is due (collective: every rank calls it every step)."""
        final = sim.step_index == sim.steps
        due = sim.t >= self.next_time - 1e-9 * sim.dt
        if final and self.written and self.written[-1]["step"] == sim.step_index:
            return
        if not (due or final):
            return
        particles, removed = self.data(sim)
        snap = write_snapshot(snapshot_path(self.directory, sim.step_index), self.comm,
                              {"time": sim.t, "step": sim.step_index}, particles, removed)
        snap["datasets"] = list(particles)
        self.written.append(snap)
        while self.next_time <= sim.t + 1e-9 * sim.dt:
            self.next_time += self.interval
        if self.comm.is_root:
            write_xdmf(self.directory / "fields.xdmf", self.written)

    def state(self) -> dict:
        return {"written": self.written, "next_time": self.next_time}

    def restore(self, state: dict) -> None:
        self.written = state["written"]
        self.next_time = state["next_time"]
        self._restored = True

"""When to write snapshots, and the XDMF file that lists them."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from psph.io import disk
from psph.io.hdf5 import file_bytes, snapshot_path, write_snapshot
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
        xdmf = self.directory / "fields.xdmf"
        disk.write(self.comm, "xdmf", xdmf, lambda: write_xdmf(xdmf, self.written),
                   cleanup=lambda: xdmf.with_suffix(".xdmf.tmp").unlink(missing_ok=True),
                   step=sim.step_index)

    def planned(self, sim) -> int:
        """How many snapshots the run will still write from its current step."""
        start = sim.step_index + (1 if self._restored or self.written else 0)
        if start > sim.steps:
            return 0
        t_end = sim.t_begin + sim.steps * sim.dt
        if self.interval <= sim.dt:
            return sim.steps - start + 1
        times = self.next_time + self.interval * np.arange(
            int((t_end - self.next_time) / self.interval + 1e-9) + 1)
        steps = np.ceil((times - sim.t_begin) / sim.dt - 1e-9).astype(np.int64)
        steps = steps[(steps >= start) & (steps <= sim.steps)]
        return int(np.unique(np.append(steps, sim.steps)).size)

    def disk_need(self, sim) -> disk.Item:
        """The snapshots still to come, each of the size of one now (collective)."""
        particles, removed = self.data(sim)
        counts = self.comm.sum(np.array([len(particles["gid"]), len(removed["gid"])]))
        blocks = {name: (values, int(counts[0]), 0) for name, values in particles.items()}
        blocks["rank"] = (np.zeros(0, dtype=np.int32), int(counts[0]), 0)
        blocks["connectivity"] = (np.zeros((0, 1), dtype=np.int64), int(counts[0]), 0)
        blocks.update({f"removed/{k}": (v, int(counts[1]), 0) for k, v in removed.items()})
        return disk.Item("snapshot", self.planned(sim), file_bytes(blocks))

    def state(self) -> dict:
        return {"written": self.written, "next_time": self.next_time}

    def restore(self, state: dict) -> None:
        self.written = state["written"]
        self.next_time = state["next_time"]
        self._restored = True

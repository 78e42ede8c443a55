"""When to write snapshots, and the XDMF file that lists them."""

from __future__ import annotations

from pathlib import Path

from psph.io.hdf5 import write_snapshot
from psph.io.xdmf import write_xdmf


class SnapshotSeries:
    """Snapshots at ``t = 0``, at the first step on or after each multiple of
    ``interval``, and at the last step; ``fields.xdmf`` is rewritten after each."""

    def __init__(self, directory, comm, interval: float):
        self.directory = Path(directory)
        self.comm = comm
        self.interval = float(interval)
        self.next_time = 0.0
        self.written: list[dict] = []

    def after_step(self, sim, final: bool = False):
        """Write a snapshot if one is due (collective: every rank calls it every step)."""
        due = sim.t >= self.next_time - 1e-9 * sim.dt
        if final and self.written and self.written[-1]["step"] == sim.step_index:
            return
        if not (due or final):
            return
        self.written.append(write_snapshot(self.directory, self.comm, sim))
        while self.next_time <= sim.t + 1e-9 * sim.dt:
            self.next_time += self.interval
        if self.comm.is_root:
            write_xdmf(self.directory / "fields.xdmf", self.written)

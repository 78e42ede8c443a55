"""Run diagnostics: the energy ledger and the per-step time series.

Energy balance (``laser-model.md``, "What a run reports")::

    absorbed = stored + lost + removed + residual

- ``absorbed``: laser energy put in, ``int sum_i P_i dt``;
- ``lost``: energy through the surfaces (convection and radiation);
- ``stored``: ``sum_i rho c_p V_i (T_i - T_0)`` over the live particles;
- ``removed``: what the removed particles carried away, ``rho c_p V (T - T_0)`` at
  removal.

The powers are integrated with the integrator's own stage weights (``b_s`` of the
Runge-Kutta tableau), so with a conservative scheme on every row the residual is at
round-off level. ``relative residual = |residual| / max(absorbed, lost, |stored|)``.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass

COLUMNS = (
    "step", "time", "removed_volume_pct", "removed_volume", "penetration_depth",
    "full_penetration",
    "max_temperature", "min_temperature", "n_interior", "n_wall", "n_surface", "n_removed",
    "absorbed", "lost", "stored", "removed_energy", "residual", "relative_residual",
    "absorbed_power", "lost_power", "wall_time",
)
"""Columns of ``diagnostics.csv``: SI units, energies in J, powers in W, time in s."""

CSV_ROW_BYTES = 24 * len(COLUMNS)
"""A row of ``diagnostics.csv``, about (a number's digits and a comma a column)."""


@dataclass
class EnergyLedger:
    absorbed: float = 0.0
    lost: float = 0.0
    removed: float = 0.0

    def residual(self, stored: float) -> float:
        return self.absorbed - self.lost - self.removed - stored

    def relative_residual(self, stored: float) -> float:
        scale = max(abs(self.absorbed), abs(self.lost), abs(stored), 1e-300)
        return abs(self.residual(stored)) / scale

    def as_dict(self) -> dict:
        return {"absorbed": self.absorbed, "lost": self.lost, "removed": self.removed}

    def restore(self, state: dict) -> None:
        self.absorbed, self.lost, self.removed = (state["absorbed"], state["lost"],
                                                  state["removed"])


class TimeSeries:
    """Rows of diagnostics kept in memory and, on the root rank, appended to a CSV file
    (flushed every row, so a run that fails keeps everything up to its last step).

    With ``comm``, ``path`` is given on every rank, the root rank writes it, and every
    row's write is agreed on (:func:`psph.io.disk.write`: a full disk ends every rank at
    that step); without, ``path`` is given on the rank that writes it, alone.

    An observer of the driver loop (:mod:`psph.stepping.driver`), carried through checkpoints."""

    key = "series"

    def __init__(self, path=None, comm=None):
        self.rows: list[dict] = []
        self.path = path
        self.comm = comm
        self._file = None
        self._writer = None

    def _write(self, what, step=None):
        if self.path is None:
            return
        if self.comm is None:
            what()
        else:
            from psph.io import disk

            disk.write(self.comm, "diagnostics", self.path, what, step=step)

    def start(self, sim=None):
        """Open the CSV file (if any) and write the rows so far: nothing is written, or
        truncated, before the run starts (a restart that fails leaves the file alone)."""
        if self._file is None:
            self._write(self._open)

    def _open(self):
        self._file = open(self.path, "w", newline="")  # noqa: SIM115 - closed in close()
        self._writer = csv.DictWriter(self._file, fieldnames=COLUMNS)
        self._writer.writeheader()
        self._writer.writerows(self.rows)
        self._file.flush()

    def _row(self, row):
        if self._file is None:
            return
        self._writer.writerow(row)
        self._file.flush()

    def append(self, row: dict):
        self.rows.append(row)
        self._write(lambda: self._row(row), step=row.get("step"))

    def disk_need(self, sim):
        """``diagnostics.csv``'s size, about (a row a step)."""
        from psph.io import disk

        return None if self.path is None else disk.Item("diagnostics file", 1,
                                                         CSV_ROW_BYTES * (sim.steps + 1))

    def close(self):
        if self._file is not None:
            self._file.close()
            self._file = None

    def after_step(self, sim, row):
        self.append(row)

    def finish(self, sim):
        self.close()

    def failed(self, sim, error):
        self.close()

    def state(self) -> dict:
        return {"rows": self.rows}

    def restore(self, state: dict) -> None:
        self.rows.extend(state["rows"])

"""A progress bar on the root rank (tqdm): simulated time, steps per second, ETA and the
removed volume so far. ``enabled=None`` turns it on only when stderr is a terminal. An
observer of the driver loop (:mod:`psph.stepping.driver`)."""

from __future__ import annotations

import sys


class ProgressBar:
    def __init__(self, comm, steps: int, enabled=None, time_unit=(1e6, "us")):
        self.bar = None
        self.scale, self.unit = time_unit
        if not comm.is_root or enabled is False:
            return
        if enabled is None and not sys.stderr.isatty():
            return
        from tqdm import tqdm

        self.bar = tqdm(total=steps, unit="step", file=sys.stderr, dynamic_ncols=True,
                        mininterval=0.5, leave=False)

    def after_step(self, sim, row):
        if self.bar is None:
            return
        self.bar.update(1)
        removed = (f", removed {row['removed_volume_pct']:.1f} %"
                   if "removed_volume_pct" in row else "")
        t = row["time"] * self.scale
        self.bar.set_postfix_str(f"t = {t:.2f}{' ' + self.unit if self.unit else ''}{removed}",
                                 refresh=False)

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None

    def finish(self, sim):
        self.close()

    def failed(self, sim, error):
        self.close()

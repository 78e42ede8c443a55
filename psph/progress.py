"""A progress bar on the root rank (tqdm): simulated time, steps per second, ETA and the
removed volume so far. ``enabled=None`` turns it on only when stderr is a terminal."""

from __future__ import annotations

import sys


class ProgressBar:
    def __init__(self, comm, steps: int, enabled=None):
        self.bar = None
        if not comm.is_root or enabled is False:
            return
        if enabled is None and not sys.stderr.isatty():
            return
        from tqdm import tqdm

        self.bar = tqdm(total=steps, unit="step", file=sys.stderr, dynamic_ncols=True,
                        mininterval=0.5, leave=False)

    def __call__(self, sim, row):
        if self.bar is None:
            return
        self.bar.update(1)
        self.bar.set_postfix_str(f"t = {row['time'] * 1e6:.2f} us, removed "
                                 f"{row['removed_volume_pct']:.1f} %", refresh=False)

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None

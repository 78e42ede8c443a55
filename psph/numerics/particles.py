"""The rank-local particle arrays: owned particles first, then ghosts."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Particles:
    """Local particles of one rank.

    Rows ``[0, n_owned)`` are owned (in global-id, i.e. spatial, order); rows
    ``[n_owned, n_local)`` are ghost copies of other ranks' particles, grouped by the
    rank that owns them. A serial run has no ghosts.
    """

    positions: np.ndarray  # (n_local, 3) float64
    gid: np.ndarray  # (n_local,) int64, the same on any number of ranks
    volume: np.ndarray  # (n_local,) float64
    on_face: np.ndarray  # (n_local,) bool: on an outer face of the box
    n_owned: int

    @property
    def n_local(self) -> int:
        return self.positions.shape[0]

    @property
    def n_ghost(self) -> int:
        return self.n_local - self.n_owned


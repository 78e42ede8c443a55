"""Growing modes of the interior lattice stencils, and the PSE blend that removes them.

On a regular lattice every interior row of a scheme has the same weights ``w_j`` at
offsets ``x_j``, so its eigenmodes are plane waves with the symbol
``S(k) = sum_j w_j (cos(k . x_j) - 1)``. A Laplacian must have ``S(k) <= 0``: a
positive value is a mode that grows whatever the time step. Measured here (dx = 1):

==============================  ===========  ==========================
scheme, kernel                  h / dx       max S(k) dx^2 (where)
==============================  ===========  ==========================
CSPM = ICSPM, cubic spline      1.25         +0.110 (k dx ~ (pi, 0.54 pi, pi))
CSPM = ICSPM, cubic spline      1.5          +0.303 (k dx = (pi, pi, pi))
RKPM, cubic spline              1.5          +0.133 (k dx = (pi, pi, pi))
every other scheme and case                  <= 0
==============================  ===========  ==========================

These are the seed's "unreliable" CSPM, ICSPM and RKPM runs with the cubic spline.
The cause is the sign change of the cubic spline's second derivative inside a wide
support, which these schemes weight directly; FMFS uses first derivatives only.

The fix: blend in the smallest fraction ``theta`` of the (conservative, positive) PSE
weights that makes the symbol non-positive at every ``k``, ``w = (1 - theta) w_scheme +
theta w_PSE``, plus a 10% margin. On the lattice both are exact for quadratic fields, so
the blend keeps the scheme's consistency there; the weights keep their sparsity, so it
costs nothing per step. ``theta = 0`` for every scheme without growing modes.
"""

from __future__ import annotations

import functools
import math

import numpy as np

MARGIN = 1.1


def _symbol_grid(points=25):
    k = np.linspace(0.0, math.pi, points)
    grid = np.stack(np.meshgrid(k, k, k, indexing="ij"), axis=-1).reshape(-1, 3)
    return grid[1:]  # leave out k = 0


def interior_symbol(scheme: str, kernel: str, h_over_dx: float, k=None) -> np.ndarray:
    """``S(k) dx^2`` of the interior lattice stencil of ``scheme`` at wavenumbers ``k dx``."""
    from psph.lattice import Lattice
    from psph.neighbors import build_neighbor_list
    from psph.operator import assemble_operator

    m = int(math.ceil(2.0 * h_over_dx)) + 1
    lattice = Lattice((-m, -m, -m), (m, m, m), 1.0)
    positions, gid, _ = lattice.generate()
    centre = int(np.flatnonzero(np.all(np.abs(positions) < 1e-12, axis=1))[0])
    neighbors = build_neighbor_list(positions, len(positions), 2.0 * h_over_dx, gid)
    rows = np.zeros(len(positions), dtype=np.bool_)
    rows[centre] = True
    op = assemble_operator(positions, np.ones(len(positions)), neighbors, scheme, kernel,
                           h_over_dx, 1.0, active_rows=rows, stabilise=False)
    col, w = op.row(centre)
    k = _symbol_grid() if k is None else k
    return (np.cos(k @ positions[col].T) - 1.0) @ w


@functools.lru_cache(maxsize=None)
def pse_blend(scheme: str, kernel: str, h_over_dx: float) -> float:
    """The PSE fraction ``theta`` that removes the growing lattice modes of ``scheme``."""
    if scheme in ("BSH", "PSE"):
        return 0.0
    s = interior_symbol(scheme, kernel, h_over_dx)
    if s.max() <= 0.0:
        return 0.0
    p = interior_symbol("PSE", kernel, h_over_dx)
    grow = s > 0.0
    theta = np.max(s[grow] / (s[grow] - p[grow]))
    return float(min(1.0, MARGIN * theta))

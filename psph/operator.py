"""The assembled Laplacian: one sparse product per evaluation.

``lap(T)_i = sum_j w_ij (T_j - T_i)`` over CSR rows (owned particles) and columns
(owned and ghost particles). Rows that are not updated (for example the fixed outer
layer of the Gaussian-pulse benchmark) are stored empty and give 0.

Correction matrices whose 1-norm condition number exceeds ``cond_limit``, or that are
singular, are never used: that particle's row falls back to the (fixed, conservative)
PSE weights, and the count is reported in :meth:`LaplacianOperator.summary`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from psph.kernels import SUPPORT_FACTOR, kernel_id
from psph.schemes import CORRECTED, assemble_weights, pse, scheme_name

DEFAULT_COND_LIMIT = 1e8
"""Largest accepted 1-norm condition number of a correction matrix."""

FALLBACK_SCHEME = "PSE"


@dataclass
class LaplacianOperator:
    """Assembled weights of one scheme over the owned rows of a rank."""

    ptr: np.ndarray
    col: np.ndarray
    val: np.ndarray
    scheme: str
    kernel: str
    h: float
    cond: np.ndarray  # per owned row; nan for rows not assembled
    fallback_rows: np.ndarray  # local row indices that fell back to PSE

    @property
    def n_rows(self) -> int:
        return self.ptr.shape[0] - 1

    @property
    def nnz(self) -> int:
        return int(self.ptr[-1])

    def apply(self, field, out, scale=1.0):
        """``out[i] = scale * sum_j w_ij (field_j - field_i)`` for every owned row ``i``.

        ``field`` holds owned then ghost values (the ghosts must be current).
        """
        _apply(self.ptr, self.col.view(np.uint32), self.val, field, out, scale)
        return out

    def summary(self) -> dict:
        """Local counts and conditioning (reduce across ranks for global figures)."""
        c = self.cond[~np.isnan(self.cond)]
        return {
            "scheme": self.scheme,
            "kernel": self.kernel,
            "rows": int(np.count_nonzero(np.diff(self.ptr))),
            "nnz": self.nnz,
            "fallback": int(self.fallback_rows.size),
            "cond_min": float(c.min()) if c.size else float("nan"),
            "cond_median": float(np.median(c)) if c.size else float("nan"),
            "cond_max": float(c.max()) if c.size else float("nan"),
        }


def assemble_operator(
    positions,
    volume,
    neighbors,
    scheme,
    kernel,
    h,
    dx,
    active_rows=None,
    cond_limit=DEFAULT_COND_LIMIT,
) -> LaplacianOperator:
    """Assemble ``scheme`` with ``kernel`` and smoothing length ``h`` into weights.

    Parameters
    ----------
    positions, volume:
        Local particles (owned first, then ghosts).
    neighbors:
        :class:`psph.neighbors.NeighborList` with radius ``2h`` over the owned rows.
    dx:
        Lattice spacing; fixes the PSE normalisation (see :mod:`psph.schemes.pse`).
    active_rows:
        Boolean mask over owned rows; rows outside it are stored empty.
    cond_limit:
        Rows whose correction matrices have a larger condition number fall back to PSE.
    """
    scheme = scheme_name(scheme)
    kid = kernel_id(kernel)
    radius = SUPPORT_FACTOR * h
    if abs(neighbors.radius - radius) > 1e-12 * radius:
        raise ValueError(f"neighbour radius {neighbors.radius} does not match 2h = {radius}")
    n_rows = neighbors.n_rows
    if active_rows is None:
        active_rows = np.ones(n_rows, dtype=np.bool_)
    rows = np.flatnonzero(active_rows).astype(np.int64)
    positions = np.ascontiguousarray(positions, dtype=np.float64)
    volume = np.ascontiguousarray(volume, dtype=np.float64)
    w = np.zeros(neighbors.nnz)
    cond = np.full(n_rows, np.nan)
    pse_scale = pse.lattice_normalisation(h, dx, radius)
    assemble_weights(scheme, positions, volume, neighbors.ptr, neighbors.col, rows, h, kid,
                     pse_scale, w, cond)
    if scheme in CORRECTED:
        bad = rows[~(cond[rows] <= cond_limit)]
    else:
        bad = np.zeros(0, dtype=np.int64)
    if bad.size:
        assemble_weights(FALLBACK_SCHEME, positions, volume, neighbors.ptr, neighbors.col,
                         bad, h, kid, pse_scale, w, np.empty(n_rows))
    ptr, col, val = _compact(neighbors.ptr, neighbors.col, w, active_rows)
    return LaplacianOperator(ptr, col, val, scheme, kernel, h, cond, bad)


def _compact(ptr, col, w, active_rows):
    if active_rows.all():
        return ptr, col, w
    lengths = np.diff(ptr) * active_rows
    new_ptr = np.zeros_like(ptr)
    np.cumsum(lengths, out=new_ptr[1:])
    keep = np.repeat(active_rows, np.diff(ptr))
    return new_ptr, np.ascontiguousarray(col[keep]), np.ascontiguousarray(w[keep])


@njit(cache=True)
def _apply(ptr, col, val, x, out, scale):
    # Unsigned indices (col is viewed as uint32) spare every load a negative-index
    # wrap-around check: 1.3 instead of 0.6 G nonzeros/s on one core here. Four partial
    # sums break the add chain; their order depends only on the row's column order
    # (global-id order), so results stay independent of the rank count.
    one = np.uint64(1)
    two = np.uint64(2)
    three = np.uint64(3)
    four = np.uint64(4)
    for i in range(ptr.shape[0] - 1):
        xi = x[i]
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        s3 = 0.0
        k = np.uint64(ptr[i])
        end = np.uint64(ptr[i + 1])
        while k + four <= end:
            s0 += val[k] * (x[col[k]] - xi)
            s1 += val[k + one] * (x[col[k + one]] - xi)
            s2 += val[k + two] * (x[col[k + two]] - xi)
            s3 += val[k + three] * (x[col[k + three]] - xi)
            k += four
        while k < end:
            s0 += val[k] * (x[col[k]] - xi)
            k += one
        out[i] = scale * ((s0 + s1) + (s2 + s3))

"""A prescribed flux into any surface through the operator's own boundary (``physics-next.md``
section 6): cut faces, the walls and bottom of a hole, a part's faces.

On a mirrored box face the flux's images (:mod:`psph.numerics.face_images`) make the
linear continuation of the boundary gradient explicit. Where the surface is wherever
removal left it, there is no plane to mirror, and the rows next to it are truncated
(their supports end at the surface). The same consistency is asked of them through the
source instead of through images: a flux ``q`` into the surface, with the profile
``T = T_s - (q / k) phi`` just under it (``phi`` the depth below the surface, the exact
solution's first-order part), must be an equilibrium of the discrete equations near the
surface, ``k L T + s = 0`` row by row. So row ``i`` takes the source

    ``s_i = q_c (L phi)_i = G_i q_c``,  ``G_i = (L phi)_i``,

``phi_j = min(depth_j, D)`` the depth of ``j`` below the tangent plane of its nearest
absorber (capped at ``D = 4 h``, so that the rows within ``2h`` of the surface, the only
ones whose supports the surface cuts, never see the cap), and ``c`` row ``i``'s nearest
absorber. On a mirrored face ``L phi`` is exactly the images' gain summed over the
face (the even images of ``phi`` are its kink at the face); on a truncated row it is the
first moment the missing half of the support does not cancel. Each absorber's power
``P_c = q_c A_c`` goes to the rows nearest to it in the shares

    ``D_ic = V_i G_i^+ / sum_{i: c(i) = c} V_i G_i^+``,

so the rows take exactly ``P_c`` (the ledger closes to round-off) and, where the
surface is flat and the flux uniform, the linear profile is the discrete equilibrium
up to the normalisation (``scale``, reported: ``sum V_i G_i^+ / A_c``, 1 where the
scheme is exact for linear fields on the rows' supports). The operator is not changed,
so neither is its spectrum.

Under MPI the surface is shared: it is small (``O(N^(2/3))`` absorbers), so every rank
gathers every absorber's plane, in the order of their global ids, and finds each of its
particles' nearest absorber in the same tree. A particle's depth is then the same on every
rank that holds it, owned or ghost, and the shares are one rank's up to the order of the
sums over the rows of each absorber.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from psph.numerics.kernels import SUPPORT_FACTOR

BAND = 2.0
"""The cap ``D`` of the depth field, in supports (``2h``): the rows within one support of
the surface see no cap."""


@dataclass
class SurfaceSpread:
    """The shares of each absorber's power over the rows nearest to it (one rank's rows;
    the absorbers are every rank's, in the order of their global ids)."""

    rows: np.ndarray  # int64: owned row i of each share
    cols: np.ndarray  # int64: the absorber c of each share, an index into the shared list
    share: np.ndarray  # D_ic (over every rank, an absorber's shares sum to 1)
    spread: np.ndarray  # bool over owned: absorbers whose power is spread
    scale: np.ndarray  # over owned absorbers: sum_i V_i G_i^+ / A_c (1 if exact)
    order: np.ndarray  # int64: the shared list's order of the ranks' absorbers, concatenated

    def deposit(self, comm, power) -> np.ndarray:
        """The power (W) each owned row takes (collective): ``power`` over this rank's
        absorbers in the order they were given to :func:`build` (0 where not spread)."""
        every = np.concatenate(comm.allgather(np.asarray(power, dtype=np.float64)))[self.order]
        return np.bincount(self.rows, weights=self.share * every[self.cols],
                           minlength=self.spread.size)


def build(op, comm, positions, gid, volume, n_owned, alive, absorbers, normals, offsets,
          area, taken=None, tree=None) -> SurfaceSpread:
    """The shares of the owned ``absorbers`` (their outward unit ``normals`` and the
    distance ``offsets`` from each to its surface along the normal, m) over the live rows
    nearest to them (collective). ``taken`` (bool over owned, or None): absorbers whose
    power goes elsewhere (the top face's images); they still count as surface for the
    depth, but give no shares. ``area``: each owned absorber's area (the normalisation's
    reference). ``tree``: a cKDTree of ``positions`` (the local particles) to reuse."""
    positions = np.ascontiguousarray(positions, dtype=np.float64)
    n_local = positions.shape[0]
    support = SUPPORT_FACTOR * op.h
    cap = BAND * support
    absorbers = np.asarray(absorbers, dtype=np.int64)
    mine = np.ones(absorbers.size) if taken is None else np.where(taken[absorbers], 0.0, 1.0)
    plane = np.einsum("ij,ij->i", positions[absorbers], normals) + offsets
    record = np.column_stack([gid[absorbers].astype(np.float64), positions[absorbers],
                              normals, plane, mine])
    shared = comm.allgather(record)
    every = np.concatenate(shared) if shared else np.zeros((0, 9))
    order = np.argsort(every[:, 0], kind="stable")
    every = every[order]
    phi = np.full(n_local, cap)
    nearest = np.full(n_local, -1, dtype=np.int64)
    if every.shape[0]:
        tree = cKDTree(positions) if tree is None else tree
        surface = cKDTree(every[:, 1:4])
        lo, hi = positions.min(axis=0) - cap - support, positions.max(axis=0) + cap + support
        close = np.flatnonzero(np.all((every[:, 1:4] >= lo) & (every[:, 1:4] <= hi), axis=1))
        if close.size:
            near = np.unique(np.concatenate(
                [np.asarray(f, np.int64) for f in
                 tree.query_ball_point(every[close, 1:4], cap + 0.25 * support)]))
            near = near[alive[near]]
            _, c = surface.query(positions[near])
            depth = every[c, 7] - np.einsum("ij,ij->i", positions[near], every[c, 4:7])
            phi[near] = np.minimum(depth, cap)
            nearest[near] = c
    gain = np.zeros(n_owned)
    op.apply(phi, gain, 1.0)
    row = np.flatnonzero(alive[:n_owned] & (nearest[:n_owned] >= 0)
                         & (phi[:n_owned] < cap - support))
    c = nearest[row]
    keep = every[c, 8] == 1.0
    row, c = row[keep], c[keep]
    g = np.maximum(gain[row], 0.0) * volume[row]
    heat = comm.sum_array(np.bincount(c, weights=g, minlength=every.shape[0]))
    keep = heat[c] > 0.0
    row, c, g = row[keep], c[keep], g[keep]
    at = np.searchsorted(every[:, 0], gid[absorbers].astype(np.float64))
    spread = np.zeros(n_owned, dtype=np.bool_)
    spread[absorbers] = (every[at, 8] == 1.0) & (heat[at] > 0.0)
    scale = np.ones(n_owned)
    chosen = spread[absorbers]
    scale[absorbers[chosen]] = heat[at[chosen]] / area[chosen]
    return SurfaceSpread(rows=row, cols=c, share=g / heat[c], spread=spread, scale=scale,
                         order=order)

"""A prescribed flux into any surface through the operator's own boundary (``physics-next.md``
section 6): cut faces, the walls and bottom of a hole, a part's faces.

On a mirrored box face the flux's images (:mod:`psph.numerics.face_images`) make the
linear continuation of the boundary gradient explicit. Where the surface is wherever
removal left it, or a part's curved face, there is no plane to mirror, and the rows next
to it are truncated (their supports end at the surface). The same consistency is asked of
them through the source instead of through images: a flux ``q`` into the surface, with the
profile ``T = T_s - (q / k) phi`` just under it (``phi`` the depth below the surface, the
exact solution's first-order part), must be an equilibrium of the discrete equations near
the surface, ``k (L T)_i + s_i / V_i = 0`` row by row. So row ``i`` takes the source

    ``s_i = q_i V_i G_i``,  ``G_i = (L phi_i)_i = -n_i . (L x)_i``,

``phi_i`` the depth below the tangent plane at row ``i``'s surface (outward normal
``n_i``), so ``G_i`` is the operator applied to the three coordinates: the first moment a
truncated support does not cancel, 0 on a full one. On a mirrored face it is exactly the
images' gain summed over the face. The rows within a support (``2h``) of the surface take
the source; each has its nearest absorber ``c``:

- on a cut (a box, or a part where removal reached): the plane through ``c``'s void normal
  a half spacing out (where the lattice's cells end), and ``c``'s power ``P_c`` in the
  shares ``D_ic = V_i G_i^+ / sum_{i: c(i) = c} V_i G_i^+`` (``scale``, reported:
  ``sum V_i G_i^+ / A_c``, 1 where the rows are exact for linear fields);
- on a part's intact surface (``surface``): the tangent plane at the row's own foot on the
  exact surface and the beam's flux per true area there, ``q_i``, pooled: the intact
  absorbers' power goes to their rows in the shares ``V_i G_i^+ q_i / sum``. A column's
  power belongs to its particle only in total; on a slope the rows of one column's
  absorber and the surface of its column differ, and per absorber shares put the flux a
  spacing off.

Each share set sums to one, so the rows take exactly the absorbers' power (the ledger
closes to round-off). The row-by-row equilibrium holds where ``G_i >= 0`` (the rows with
``G_i < 0`` take nothing) and the normalisation is 1; elsewhere the shares are the
nearest consistent distribution of the power that must enter (the normalisation is
reported). Only the rows under the surface (depth 0 to ``2h`` below their plane) take a
share. At a part's edge a row takes the nearest face that the beam reaches
(:meth:`psph.geometry.solid.Solid.lit_foot`), so the rows under the lit face next to a
hole's rim keep their flux. The operator is not changed, so neither is its spectrum.

Under MPI the surface is shared: it is small (``O(N^(2/3))`` absorbers), so every rank
gathers every absorber's plane, in the order of their global ids, and finds each of its
rows' nearest absorber in the same tree; the shares are one rank's up to the order of the
sums over the rows of each absorber (and of the pool).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from psph.numerics.kernels import SUPPORT_FACTOR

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
    pooled: np.ndarray  # bool over the shared list: absorbers whose power is pooled (the
    # intact surface of a part: its rows take the flux at their feet), the pool's index
    # being the list's length

    def deposit(self, comm, power) -> np.ndarray:
        """The power (W) each owned row takes (collective): ``power`` over this rank's
        absorbers in the order they were given to :func:`build` (0 where not spread)."""
        every = np.concatenate(comm.allgather(np.asarray(power, dtype=np.float64)))[self.order]
        every = np.append(every, every[self.pooled].sum())  # the same order on every rank
        return np.bincount(self.rows, weights=self.share * every[self.cols],
                           minlength=self.spread.size)


def build(op, comm, positions, gid, volume, n_owned, alive, absorbers, normals, offsets,
          area, taken=None, tree=None, surface=None, exact=None) -> SurfaceSpread:
    """The shares of the owned ``absorbers`` (their outward unit ``normals`` and the
    distance ``offsets`` from each to its surface along the normal, m) over the live rows
    within a support of the surface, each row with its nearest absorber (collective).
    ``taken`` (bool over owned, or None): absorbers whose power goes elsewhere (the top
    face's images); they still count as surface, but give no shares. ``area``: each owned
    absorber's area (the normalisation's reference). ``tree``: a cKDTree of ``positions``
    (the local particles) to reuse. ``surface``: on a part, a function of points giving
    ``(depth, outward normal, flux)`` at the foot of each point's perpendicular on the
    exact surface (the flux per true area, any unit); the rows of the absorbers marked
    ``exact`` (bool over ``absorbers``: those removal has not reached) then take the
    tangent plane at their own foot and ``V_i G_i^+`` times the flux there, in shares of
    those absorbers' pooled power."""
    positions = np.ascontiguousarray(positions, dtype=np.float64)
    n_local = positions.shape[0]
    support = SUPPORT_FACTOR * op.h
    absorbers = np.asarray(absorbers, dtype=np.int64)
    mine = np.ones(absorbers.size) if taken is None else np.where(taken[absorbers], 0.0, 1.0)
    plane = np.einsum("ij,ij->i", positions[absorbers], normals) + offsets
    geometric = (np.zeros(absorbers.size) if surface is None or exact is None
                 else np.asarray(exact, dtype=np.float64))
    record = np.column_stack([gid[absorbers].astype(np.float64), positions[absorbers],
                              normals, plane, mine, geometric])
    shared = comm.allgather(record)
    every = np.concatenate(shared) if shared else np.zeros((0, 10))
    order = np.argsort(every[:, 0], kind="stable")
    every = every[order]
    m = every.shape[0]
    # the owned live rows within a support of the surface, and their nearest absorbers
    row = np.zeros(0, dtype=np.int64)
    c = np.zeros(0, dtype=np.int64)
    if m:
        tree = cKDTree(positions) if tree is None else tree
        lo = positions.min(axis=0) - 2.0 * support
        hi = positions.max(axis=0) + 2.0 * support
        close = np.flatnonzero(np.all((every[:, 1:4] >= lo) & (every[:, 1:4] <= hi), axis=1))
        if close.size:
            pairs = cKDTree(every[close, 1:4]).sparse_distance_matrix(
                tree, 1.25 * support, output_type="ndarray")
            near = np.unique(pairs["j"]).astype(np.int64)
            near = near[(near < n_owned) & alive[near]]
            _, c = cKDTree(every[:, 1:4]).query(positions[near])
            depth = every[c, 7] - np.einsum("ij,ij->i", positions[near], every[c, 4:7])
            if surface is not None:  # an intact part's rows: the depth below its surface
                exact_near = every[c, 9] == 1.0
                if np.any(exact_near):
                    depth[exact_near] = surface(positions[near[exact_near]])[0]
            under = (depth >= 0.0) & (depth < support)  # the rows under the surface
            row = near[under]
            c = c[under]
    keep = every[c, 8] == 1.0
    row, c = row[keep], c[keep]
    normal = every[c, 4:7]
    pooled = np.zeros(m, dtype=np.bool_)
    flux = np.ones(row.size)
    if surface is not None:
        pooled = (every[:, 9] == 1.0) & (every[:, 8] == 1.0)
        at_foot = pooled[c]
        if np.any(at_foot):
            _, normal[at_foot], flux[at_foot] = surface(positions[row[at_foot]])
    # G_i = (L phi)_i with phi the depth below the row's tangent plane: -n . (L x)_i
    moment = np.zeros((3, n_owned))
    for axis in range(3):
        op.apply(np.ascontiguousarray(positions[:, axis]), moment[axis], 1.0)
    gain = -np.einsum("ij,ji->i", normal, moment[:, row])
    g = np.maximum(gain, 0.0) * volume[row] * flux
    if surface is not None:
        c = np.where(at_foot, m, c)
    heat = comm.sum_array(np.bincount(c, weights=g, minlength=m + 1))
    keep = heat[c] > 0.0
    row, c, g = row[keep], c[keep], g[keep]
    heat[:m][pooled] = heat[m]  # each pooled absorber's power goes with the pool's rows
    at = np.searchsorted(every[:, 0], gid[absorbers].astype(np.float64))
    spread = np.zeros(n_owned, dtype=np.bool_)
    spread[absorbers] = (every[at, 8] == 1.0) & (heat[at] > 0.0)
    scale = np.ones(n_owned)
    chosen = spread[absorbers] & ~pooled[at]  # a pooled absorber's scale stays 1
    scale[absorbers[chosen]] = heat[at[chosen]] / area[chosen]
    return SurfaceSpread(rows=row, cols=c, share=g / heat[c], spread=spread, scale=scale,
                         order=order, pooled=pooled)


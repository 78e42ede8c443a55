"""The neighbour pairs by brute force (a k-d tree and the same arithmetic and cut-off as
:mod:`psph.numerics.neighbours`): the reference the neighbour-list tests compare with."""

import numpy as np
from scipy.spatial import cKDTree

from psph.numerics.neighbours import PAIR_MARGIN, NeighborList


def reference_pairs(pos, rows, radius):
    """For each index in ``rows``: the sorted ``j != i`` with ``r_ij < radius (1 - PAIR_MARGIN)``,
    ``r_ij^2`` summed as ``dx*dx + dy*dy + dz*dz``."""
    tree = cKDTree(pos)
    cut = (radius * (1 - PAIR_MARGIN)) ** 2
    out = []
    for i in rows:
        cand = tree.query_ball_point(pos[i], radius * (1 + 1e-9))
        d = pos[cand] - pos[i]
        r2 = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2]
        out.append(sorted(int(j) for j, s in zip(cand, r2) if s < cut and j != i))
    return out


def reference_list(pos, n_rows, radius, gid=None):
    """The neighbour lists of :func:`reference_pairs` as a ``NeighborList`` (columns in
    ``gid`` order), for clouds that are not lattice nodes."""
    gid = np.arange(len(pos)) if gid is None else np.asarray(gid)
    rows = [sorted(r, key=lambda j: gid[j]) for r in reference_pairs(pos, range(n_rows), radius)]
    ptr = np.concatenate(([0], np.cumsum([len(r) for r in rows]))).astype(np.int64)
    col = np.array([j for r in rows for j in r], dtype=np.int32)
    return NeighborList(ptr, col, float(radius))

"""The neighbour pairs by brute force (a k-d tree and the same arithmetic and cut-off as
:mod:`psph.numerics.neighbours`): the reference the neighbour-list tests compare with."""

from scipy.spatial import cKDTree

from psph.numerics.neighbours import PAIR_MARGIN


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

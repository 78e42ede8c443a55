"""How well conditioned the corrected schemes' rows are, over all ranks."""

from __future__ import annotations

import numpy as np


def conditioning(op, comm) -> dict:
    """The distribution over all ranks of the correction matrices' 1-norm condition
    numbers: ``min``, ``median``, ``max``, ``over_limit`` (above ``op.cond_limit``) and
    ``fallback`` (rows that fell back to PSE), ``blend_fallback`` (rows whose blend
    partner did); BSH and PSE rows count 1 (nothing to invert). Collective."""
    parts = comm.gather(op.cond[~np.isnan(op.cond)])
    stats = None
    if comm.is_root:
        c = np.concatenate(parts)
        stats = ({"min": float(c.min()), "median": float(np.median(c)), "max": float(c.max()),
                  "over_limit": int(np.count_nonzero(c > op.cond_limit))} if c.size else {})
    stats = comm.bcast(stats)
    stats["fallback"] = comm.sum(int(np.count_nonzero(op.fallback)))
    stats["blend_fallback"] = comm.sum(int(np.count_nonzero(op.blend_fallback)))
    return stats

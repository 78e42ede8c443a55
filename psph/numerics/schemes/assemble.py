"""Assembly of any scheme's weights over CSR neighbour lists (one entry point)."""

from __future__ import annotations

import numpy as np

from psph.numerics.schemes import SCHEMES, bsh, cspm, fmfs, pse, rkpm

NO_MIRROR = (np.zeros(3), np.zeros(3))


def assemble_weights(scheme, pos, vol, ptr, col, rows, h, kernel, pse_scale, w, cond,
                     mirror=None):
    """Fill ``w`` (aligned with ``col``) and ``cond`` for the given rows of ``scheme``.

    ``cond`` gets the condition number of the row's correction matrices (1 for BSH and
    PSE, ``inf`` where a matrix is singular). ``mirror = (lo, hi)`` makes the faces of
    that box reflect (see :func:`psph.numerics.schemes.pse.assemble`): every scheme then sums
    over the mirror images of the neighbours, and of the particle itself, in the faces
    near the row, as if the cloud went on evenly across every face.
    """
    use = mirror is not None
    lo, hi = (np.asarray(m, dtype=np.float64) for m in (mirror if use else NO_MIRROR))
    if scheme == "BSH":
        bsh.assemble(pos, vol, ptr, col, rows, h, kernel, w, cond, use, lo, hi)
    elif scheme == "PSE":
        pse.assemble(pos, vol, ptr, col, rows, h, pse_scale, w, cond, use, lo, hi)
    elif scheme == "RKPM":
        rkpm.assemble(pos, vol, ptr, col, rows, h, kernel, w, cond, use, lo, hi)
    elif scheme in ("CSPM", "ICSPM"):
        cspm.assemble(pos, vol, ptr, col, rows, h, kernel, scheme == "ICSPM", w, cond, use, lo,
                      hi)
    elif scheme == "FMFS":
        fmfs.assemble(pos, vol, ptr, col, rows, h, kernel, w, cond, use, lo, hi)
    else:
        raise ValueError(f"unknown scheme {scheme!r}; choose one of {', '.join(SCHEMES)}")

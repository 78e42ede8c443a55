"""The six Laplacian schemes, each assembled once into pair weights.

Every scheme is linear in the differences ``T_j - T_i``, so it reduces to weights
``w_ij`` over the CSR neighbour lists: ``lap T_i = sum_j w_ij (T_j - T_i)``. The weights
depend only on positions and volumes and are assembled once, at setup.

=======  ==================================  =================  ============
scheme   module                              consistency        conservative
=======  ==================================  =================  ============
BSH      :mod:`psph.schemes.bsh`              none               yes
PSE      :mod:`psph.schemes.pse`              none (see module)  yes
RKPM     :mod:`psph.schemes.rkpm`             first order        no
CSPM     :mod:`psph.schemes.cspm`             first order        no
ICSPM    :mod:`psph.schemes.cspm` (improved)  second order       no
FMFS     :mod:`psph.schemes.fmfs`             second order       no
=======  ==================================  =================  ============
"""

from __future__ import annotations

import numpy as np

from psph.schemes import bsh, cspm, fmfs, pse, rkpm

SCHEMES = ("BSH", "PSE", "RKPM", "CSPM", "ICSPM", "FMFS")
"""Legal scheme names."""

CORRECTED = frozenset({"RKPM", "CSPM", "ICSPM", "FMFS"})
"""Schemes that invert a correction matrix per particle (and may fall back)."""


def scheme_name(name: str) -> str:
    """Canonical (upper-case) scheme name; ``ValueError`` naming the legal choices."""
    canonical = str(name).upper()
    if canonical not in SCHEMES:
        raise ValueError(f"unknown scheme {name!r}; choose one of {', '.join(SCHEMES)}")
    return canonical


NO_MIRROR = (np.zeros(3), np.zeros(3))


def assemble_weights(scheme, pos, vol, ptr, col, rows, h, kernel, pse_scale, w, cond,
                     mirror=None):
    """Fill ``w`` (aligned with ``col``) and ``cond`` for the given rows of ``scheme``.

    ``cond`` gets the condition number of the row's correction matrices (1 for BSH and
    PSE, ``inf`` where a matrix is singular). ``mirror = (lo, hi)`` makes the faces of
    that box reflect (see :func:`psph.schemes.pse.assemble`): every scheme then sums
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

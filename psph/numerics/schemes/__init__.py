"""The six Laplacian schemes, each assembled once into pair weights.

Every scheme is linear in the differences ``T_j - T_i``, so it reduces to weights
``w_ij`` over the CSR neighbour lists: ``lap T_i = sum_j w_ij (T_j - T_i)``. The weights
depend only on positions and volumes and are assembled once, at setup
(:func:`psph.numerics.schemes.assemble.assemble_weights`). This module holds only the names, so
that reading a scene needs no compiled code.

=======  ==================================  =================  ============
scheme   module                              consistency        conservative
=======  ==================================  =================  ============
BSH      :mod:`psph.numerics.schemes.bsh`              none               yes
PSE      :mod:`psph.numerics.schemes.pse`              none (see module)  yes
RKPM     :mod:`psph.numerics.schemes.rkpm`             first order        no
CSPM     :mod:`psph.numerics.schemes.cspm`             first order        no
ICSPM    :mod:`psph.numerics.schemes.cspm` (improved)  second order       no
FMFS     :mod:`psph.numerics.schemes.fmfs`             second order       no
=======  ==================================  =================  ============
"""

from __future__ import annotations

SCHEMES = ("BSH", "PSE", "RKPM", "CSPM", "ICSPM", "FMFS")
"""Legal scheme names."""

CORRECTED = frozenset({"RKPM", "CSPM", "ICSPM", "FMFS"})
"""Schemes that invert a correction matrix per particle (and may fall back)."""

CONSERVATIVE = frozenset({"BSH", "PSE"})
"""Schemes whose weights are symmetric by construction (``V_i w_ij = V_j w_ji``)."""


def scheme_name(name: str) -> str:
    """Canonical (upper-case) scheme name; ``ValueError`` naming the legal choices."""
    canonical = str(name).upper()
    if canonical not in SCHEMES:
        raise ValueError(f"unknown scheme {name!r}; choose one of {', '.join(SCHEMES)}")
    return canonical

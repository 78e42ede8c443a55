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

**Jittered clouds** (:func:`jittered_blend`). On a cloud jittered by +-0.25 dx, CSPM and
ICSPM grow for *every* kernel and h (``studies/hard_spectra.py``; ``docs/numerics.md``):
with the rows next to a fixed boundary given PSE, the rightmost eigenvalue is still
+0.03 to +0.16 of the spectral radius, a real mode of the bulk. It lives on clusters
of rows whose weight sum ``sum_j w_ij`` is small or negative, i.e. whose diagonal
``-sum_j w_ij`` is close to zero or positive: a particle that heats itself. No local
row criterion isolates them (the weight sums spread smoothly from negative to twice
PSE's), so the fix is a blend with FMFS, the corrected scheme without growing modes on
these clouds: ``w = (1 - theta) w_scheme + theta w_FMFS``. Both are exact for linear
fields on any cloud, so the blend keeps CSPM's consistency (PSE would lose it). The
smallest ``theta`` that removes the growth, by bisection on ARPACK's rightmost
eigenvalue on two 15^3 clouds, is 0.08 to 0.19 over both kernels and h/dx in {1,
1.25, 1.5}; :data:`JITTER_BLEND` takes 0.3, a margin of 1.6. RKPM with the cubic spline
at h = 1.5 dx grows too, slowly (+3.4e-3 of the radius on a 17^3 cloud) and needs
theta = 0.008 on three 17^3 clouds; it takes 0.05 at every kernel and h (a blend of
two linearly exact schemes costs RKPM no consistency). The tests check these on
other clouds than the ones that sized them (``tests/test_hard_spectra.py``).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from psph.numerics.lattice import Lattice
from psph.numerics.neighbours import build_neighbor_list
from psph.numerics.operator import assemble_operator

MARGIN = 1.1

ONE_SIDED_SCHEMES = ("CSPM", "ICSPM")
"""Schemes whose rows on one-sided supports (cut by a box face that is not mirrored,
or next to a fixed layer) grow, at up to the spectral radius with h = 1.5 dx even with
the jitter blend, and are therefore given the surface scheme (PSE by default) there.
BSH, PSE, FMFS and (blended) RKPM rows have no growing mode there (``docs/numerics.md``)."""

JITTER_BLEND = {"CSPM": 0.3, "ICSPM": 0.3, "RKPM": 0.05}
"""The FMFS fraction blended into each scheme on jittered clouds (others: none)."""


def _symbol_grid(points=25):
    k = np.linspace(0.0, math.pi, points)
    grid = np.stack(np.meshgrid(k, k, k, indexing="ij"), axis=-1).reshape(-1, 3)
    return grid[1:]  # leave out k = 0


def interior_stencil(scheme: str, kernel: str, h_over_dx: float) -> tuple:
    """``(offsets, weights)`` of the interior row of ``scheme`` on the unit lattice
    (``dx = 1``): the neighbours' offsets ``x_j`` and weights ``w_j``."""
    m = int(math.ceil(2.0 * h_over_dx)) + 1
    lattice = Lattice((-m, -m, -m), (m, m, m), 1.0)
    positions, gid, _ = lattice.generate()
    centre = int(np.flatnonzero(np.all(np.abs(positions) < 1e-12, axis=1))[0])
    neighbors = build_neighbor_list(positions, len(positions), 2.0 * h_over_dx, gid, lattice)
    rows = np.zeros(len(positions), dtype=np.bool_)
    rows[centre] = True
    op = assemble_operator(positions, np.ones(len(positions)), neighbors, scheme, kernel,
                           h_over_dx, 1.0, active_rows=rows)
    col, w = op.row(centre)
    return positions[col], w


def interior_symbol(scheme: str, kernel: str, h_over_dx: float, k=None) -> np.ndarray:
    """``S(k) dx^2`` of the interior lattice stencil of ``scheme`` at wavenumbers ``k dx``."""
    offsets, w = interior_stencil(scheme, kernel, h_over_dx)
    k = _symbol_grid() if k is None else k
    return (np.cos(k @ offsets.T) - 1.0) @ w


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


def blend_for(scheme: str, kernel: str, h_over_dx: float, cloud: str) -> tuple[str, float]:
    """``(partner scheme, theta)`` of the stabilising blend of ``scheme`` on a ``cloud``
    that is ``"lattice"`` (:func:`pse_blend`) or ``"jittered"`` (:data:`JITTER_BLEND` of
    FMFS for RKPM, CSPM and ICSPM, nothing for the others)."""
    if cloud == "lattice":
        return "PSE", pse_blend(scheme, kernel, h_over_dx)
    if cloud == "jittered":
        return "FMFS", JITTER_BLEND.get(scheme, 0.0)
    raise ValueError(f"unknown cloud {cloud!r}; choose one of lattice, jittered")


def near_faces(positions, lo, hi, radius, dx, jitter=0.0) -> np.ndarray:
    """Particles whose support of ``radius`` is cut by a face of the box ``[lo, hi]``
    (one-sided unless the face is mirrored). The outermost layer of a lattice of
    spacing ``dx`` sits on the faces, so the support of a particle ``gap`` from a face
    misses a particle when the first layer beyond it, ``gap + dx`` away less up to
    ``jitter`` dx of jitter, is inside the radius."""
    positions = np.asarray(positions)
    gap = np.minimum(positions - np.asarray(lo), np.asarray(hi) - positions).min(axis=1)
    return _cut(gap, radius, dx, jitter)


def any_cut_support(radius, dx, jitter=0.0) -> bool:
    """Whether :func:`near_faces` flags any row beyond the face layer: the first layer
    inside sits at least ``(1 - jitter) dx`` from the face."""
    return bool(_cut(dx * (1.0 - jitter), radius, dx, jitter))


def _cut(gap, radius, dx, jitter):
    return gap + dx * (1.0 - jitter) < radius * (1.0 - 1e-9)


def _bulk_grows(scheme: str, kernel: str, h_over_dx: float, cloud: str) -> bool:
    """Whether the raw interior rows of ``scheme`` are known to grow on ``cloud``: the
    lattice symbol (:func:`pse_blend`), or the measured jittered spectra (CSPM and ICSPM
    at every kernel and h; RKPM with the cubic spline at 1.5 dx)."""
    if cloud == "lattice":
        return pse_blend(scheme, kernel, h_over_dx) > 0.0
    if scheme in ("CSPM", "ICSPM"):
        return True
    return scheme == "RKPM" and kernel == "cubic_spline" and h_over_dx >= 1.5


def untreated_modes(scheme: str, kernel: str, h_over_dx: float, cloud: str, stabilise: bool,
                    one_sided_scheme: str | None) -> str | None:
    """A warning naming the growing modes that a run leaves in place (None: none known):
    the treatments of this module switched off where they are needed.
    ``one_sided_scheme``: the scheme of the rows on one-sided supports (None: there are
    none)."""
    left = []
    if not stabilise and _bulk_grows(scheme, kernel, h_over_dx, cloud):
        left.append(f"the {cloud} cloud's bulk (stabilise = false)")
    if one_sided_scheme in ONE_SIDED_SCHEMES:
        left.append(f"the one-sided rows ({one_sided_scheme})")
    if not left:
        return None
    return (f"{scheme} with the {kernel} at h = {h_over_dx} dx has eigenvalues with a "
            f"positive real part in {' and '.join(left)}: modes that grow whatever the time "
            f"step (measured rates: docs/numerics.md, 'Growing modes on hard clouds', "
            f"studies/hard_spectra.py)")

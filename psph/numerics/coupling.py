"""Energy-exact coupling of rows assembled with different schemes (``numerics.coupling``).

An operator ``lap T_i = sum_j w_ij (T_j - T_i)`` conserves energy (``sum_i V_i lap T_i =
0`` for every field, with insulated faces) exactly when every pair's conductance is
shared: ``V_i w_ij = V_j w_ji``. BSH and PSE weights have that property by construction
(``w_ij`` is ``V_j`` times a function of ``|x_ij|``), also through mirror images; on the
regular lattice with complete (mirrored) supports the corrected schemes' weights are
symmetric too. A pair whose two rows use *different* schemes, FMFS inside and PSE on
the surface rows (the seed's choice), breaks it: ``V_i w^FMFS_ij != V_j w^PSE_ji``, and
the drilling run's energy residual grew with resolution (4.8e-4 at 27k, 1.3e-2 at
1.6M; ``docs/physics-models.md``).

``coupling = "pairs"`` gives every such *cross pair* one conductance: both rows take
the weight of the pair scheme (:func:`pair_scheme`: the conservative one of the two, the
surface scheme's if both are, PSE if neither is), a function of the pair alone, so the
two rows compute the same conductance on any rank without talking. The other entries of
each row keep their own scheme's weights. The rows' sets are given by
``operator.column_set`` over the local particles (owned and ghost): 0 for the interior
scheme, 1 for the surface scheme, -1 for a row that is not updated (a fixed layer: its
pairs are not touched, and exchange no energy that could be conserved).

Cost in accuracy: an interior row next to a surface row loses its scheme's exactness on
the cross entries (the surface rows are zeroth-order already); ``physics-models.md``
measures the surface temperature under a Gaussian flux with both couplings.
``coupling = "average"`` is for the corrected schemes (RKPM, CSPM, ICSPM), whose own
weights are not symmetric where a support is cut (next to a face, the hole, or rows of
the other set): every pair takes the mean of its two rows' conductances,
``V_i w_ij = V_j w_ji = (V_i w^own_ij + V_j w^own_ji) / 2`` (:func:`average`). The
operator becomes ``V^-1 K`` with ``K`` symmetric and of zero row sums, so energy is
conserved to round-off and the spectrum is real; it keeps no growing mode on the sheet
(intact and after removal, mirror and one-sided walls; ``tests/test_hard_spectra.py``).
Each row's own weights are kept (``operator.own``); a pair with a ghost needs the
ghost's own row, which its owner sends (:func:`average`, one exchange with each peer,
only for the pairs that touch a row rebuilt since the last call).
``coupling = "rows"`` is the seed's: every row its own scheme's weights.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from psph.numerics.csr import rows_with_marked_column
from psph.numerics.schemes import CONSERVATIVE
from psph.numerics.schemes.assemble import assemble_weights

COUPLINGS = ("auto", "pairs", "average", "rows")

PAIR_SAFE = frozenset({"BSH", "PSE", "FMFS"})
"""Interior schemes whose rows stay free of growing modes with the pair coupling. RKPM,
CSPM and ICSPM are not among them: with the PSE weight on their cross pairs the sheet's
operator grows (rightmost eigenvalue +5.6e-3 of the spectral radius for CSPM and ICSPM
with the cubic spline at h = 1.5 dx, +3.2e-3 for RKPM, on a 60 um cube;
``tests/test_hard_spectra.py``), so ``"auto"`` gives them the averaged conductances."""

FALLBACK = "PSE"

INTERIOR_SET = np.int8(0)
SURFACE_SET = np.int8(1)
NO_ROW = np.int8(-1)


AVERAGE_GROWS = {("RKPM", "cubic_spline", 1.25, "one_sided"): 2.7e-2}
"""Configurations ``(scheme, kernel, h/dx, walls)`` whose averaged conductances were
measured to grow a mode (rightmost eigenvalue over the spectral radius), on the 60 um
cube of the sheet at the rows two cells from a corner (cut by three one-sided faces);
``"auto"`` keeps their rows' own weights (``tests/test_hard_spectra.py``). Every other
corrected configuration on that cube, intact and after removal, stays at round-off."""


def _key(num):
    return (num.scheme, num.kernel, float(num.h_over_dx), getattr(num, "walls", None))


def resolve(coupling: str, num) -> str:
    """The coupling that ``num.coupling`` means for the numerics ``num``: ``"auto"`` is
    ``"pairs"`` for an interior scheme of :data:`PAIR_SAFE`, ``"average"`` for the
    others, but ``"rows"`` in the configurations of :data:`AVERAGE_GROWS`."""
    if coupling == "auto":
        if num.scheme in PAIR_SAFE:
            return "pairs"
        return "rows" if _key(num) in AVERAGE_GROWS else "average"
    return coupling


def growth_warning(coupling: str, num) -> str | None:
    """The warning for a coupling that leaves growing modes (None if it does not)."""
    if coupling == "pairs" and num.scheme not in PAIR_SAFE:
        return (f"numerics.coupling = 'pairs' with numerics.scheme = {num.scheme!r}: the "
                f"cross pairs' PSE weights leave growing modes next to the surface rows of "
                f"a {num.scheme} operator; use coupling = 'auto' (the averaged "
                f"conductances) or a scheme of {', '.join(sorted(PAIR_SAFE))}")
    if coupling == "average" and _key(num) in AVERAGE_GROWS:
        return (f"numerics.coupling = 'average' with {num.scheme}, {num.kernel}, "
                f"h_over_dx = {num.h_over_dx:g} and walls = {num.walls!r} grows a mode "
                f"(measured {AVERAGE_GROWS[_key(num)]:.1e} of the spectral radius); use coupling = "
                f"'auto' (each row its own weights here)")
    return None


def pair_scheme(scheme: str, surface_scheme: str) -> str:
    """The scheme whose (symmetric) weight a cross pair takes: the surface scheme if it
    is conservative, else the interior scheme if it is, else PSE."""
    for s in (surface_scheme, scheme):
        if s in CONSERVATIVE:
            return s
    return FALLBACK


def row_sets(active, surface) -> np.ndarray:
    """The set of each owned row (int8): -1 not updated, 1 surface scheme, 0 interior."""
    sets = np.where(np.asarray(surface, dtype=np.bool_), SURFACE_SET, INTERIOR_SET)
    sets = sets.astype(np.int8)
    if active is not None:
        sets[~np.asarray(active, dtype=np.bool_)] = NO_ROW
    return sets


def couple(op, positions, volume, ptr, end, col, rows, w, kernel_id, pse_scale, wptr=None):
    """Give the cross pairs of ``rows`` (row ``i`` in ``col[ptr[i]:end[i]]``, its weights
    in ``w`` from ``wptr[i]`` on; None: aligned with ``col``) the pair scheme's weights,
    in place. A cross pair's weight is a function of the pair alone (the pair scheme is
    BSH or PSE), so it comes out the same bit for bit in whichever row list it is made,
    and only the cross pairs are assembled."""
    if op.column_set is None or rows.size == 0:
        return
    sets = op.column_set
    crossing = rows[_has_cross(ptr, end, col, rows, sets)]
    if crossing.size == 0:
        return
    n = int(crossing.max()) + 1  # the sub-lists need not span every row
    lengths = np.zeros(n, dtype=np.int64)
    lengths[crossing] = _cross_counts(ptr, end, col, crossing, sets)
    sub_ptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(lengths, out=sub_ptr[1:])
    sub_col = np.empty(int(sub_ptr[-1]), dtype=col.dtype)
    _gather_cross(ptr, end, col, crossing, sets, sub_ptr, sub_col)
    w_pair = np.zeros(sub_col.shape[0])
    assemble_weights(op.pair_scheme, positions, volume, sub_ptr, sub_col, crossing, op.h,
                     kernel_id, pse_scale, w_pair, np.empty(n), op.mirror)
    _scatter_cross(sub_ptr, w_pair, ptr, end, col, crossing, sets, w,
                   ptr if wptr is None else wptr)


@njit(cache=True)
def _has_cross(ptr, end, col, rows, sets):
    """Which of ``rows`` list a column of another (updated) set."""
    out = np.zeros(rows.shape[0], dtype=np.bool_)
    for n in range(rows.shape[0]):
        i = rows[n]
        s = sets[i]
        if s < 0:
            continue
        for k in range(ptr[i], end[i]):
            c = sets[col[k]]
            if c >= 0 and c != s:
                out[n] = True
                break
    return out


@njit(cache=True, inline="always")
def _crosses(sets, s, c):
    return c >= 0 and c != s


@njit(cache=True)
def _cross_counts(ptr, end, col, rows, sets):
    out = np.zeros(rows.shape[0], dtype=np.int64)
    for n in range(rows.shape[0]):
        i = rows[n]
        for k in range(ptr[i], end[i]):
            out[n] += _crosses(sets, sets[i], sets[col[k]])
    return out


@njit(cache=True)
def _gather_cross(ptr, end, col, rows, sets, sub_ptr, sub_col):
    """The cross columns of ``rows``, in order, into ``sub_col`` (row ``i`` from
    ``sub_ptr[i]``)."""
    for n in range(rows.shape[0]):
        i = rows[n]
        m = sub_ptr[i]
        for k in range(ptr[i], end[i]):
            if _crosses(sets, sets[i], sets[col[k]]):
                sub_col[m] = col[k]
                m += 1


@njit(cache=True)
def _scatter_cross(sub_ptr, w_pair, ptr, end, col, rows, sets, w, wptr):
    """The cross pairs' weights (in :func:`_gather_cross`'s order) into the rows' slots."""
    for n in range(rows.shape[0]):
        i = rows[n]
        m = sub_ptr[i]
        for k in range(ptr[i], end[i]):
            if _crosses(sets, sets[i], sets[col[k]]):
                w[wptr[i] + k - ptr[i]] = w_pair[m]
                m += 1


def own_is_pair(op, row_set) -> bool:
    """Whether the rows of ``row_set`` take the pair scheme's weights anyway (then a
    neighbour changing set changes none of their weights)."""
    if row_set == SURFACE_SET:
        return op.surface_scheme == op.pair_scheme
    return op.scheme == op.pair_scheme and op.blend == 0.0


def flipped_columns(op, halo, n_owned):
    """After the owned rows' sets changed
    (:meth:`psph.numerics.operator.LaplacianOperator.rebuild_rows`), exchange the sets through the halo (collective) and return ``(owned, ghosts)``: the
    live local particles whose set changed since the last call (ghosts numbered from 0
    at the first ghost)."""
    sets = op.column_set
    before = sets[n_owned:].copy()
    halo.update(sets)
    after = sets[n_owned:]
    ghosts = np.flatnonzero((before != after) & (after >= 0))
    owned = np.flatnonzero(op.flipped)
    op.flipped[:] = False
    return owned, ghosts


# --- averaged conductances (coupling = "average") ---------------------------------------

def average(op, halo, volume, gid) -> np.ndarray:
    """Give every pair that touches a row rebuilt since the last call (``op.touched``:
    all rows after the assembly) the mean of its two rows' own conductances, in
    ``op.val`` (from ``op.own``, aligned with ``op.col``); the pairs with a ghost get the
    ghost's own conductance from its owner, one message each way with each peer.
    Collective. Returns the owned rows whose weights may have changed (they left the
    template beforehand: the rows that can be written get storage first).

    Both rows of a pair compute ``G = (V_i w_ij + V_j w_ji) / 2`` from the same two
    products (an addition commutes), so ``G`` is the same bits on both sides and on
    any rank count; ``w_ij = G / V_i`` then gives back ``V_i w_ij = G`` exactly where
    the volumes differ by powers of two (the lattice's cells), to an ulp otherwise.
    The template (``operator.use_template``, after the set-up's average) snaps the bulk
    rows to the centre row's weights: those pairs are symmetric to ~1e-14 relative.
    ``gid`` (over the local particles) orders each row's columns (the neighbour
    lists are sorted by it), for a binary search of the partner's slot."""
    n = op.n_rows
    touched = np.zeros(volume.shape[0], dtype=np.bool_)  # owned: rebuilt; ghosts: by peers
    touched[:n] = op.touched
    if halo is not None:
        halo.update(touched)
    hit = np.zeros(n, dtype=np.bool_)  # owned rows whose slots this call wrote
    if op.uses_template.any():  # the rows this call can write need storage of their own
        op.materialise(np.flatnonzero(op.touched
                                      | rows_with_marked_column(op.ptr, op.end, op.col, touched)))
    _average_owned(op.ptr, op.end, op.col, op.own, volume, op.val, op.vptr,
                   np.flatnonzero(op.touched), n, gid, hit)
    if halo is not None and halo.peers:
        sends = {}
        for p in halo.peers:
            block = halo.recv_slice[p]
            send = halo.send_index[p]
            if not (touched[send].any() or touched[block].any()):  # nothing changed there
                sends[p] = np.empty((0, 3))
                continue
            size = int(np.sum(op.end[send] - op.ptr[send]))
            out = np.empty((size, 3))
            used = _outgoing(op.ptr, op.end, op.col, op.own, volume, send, block.start,
                             block.stop, touched, out)
            sends[p] = out[:used]
        for p, got in halo.swap(sends).items():
            _incoming(op.ptr, op.end, op.col, op.own, volume, op.val, op.vptr,
                      halo.send_index[p], halo.recv_slice[p].start, got, gid, hit)
    op.touched[:] = False
    return np.flatnonzero(hit)


@njit(cache=True)
def _slot_of(ptr, end, col, i, j, gid):
    """The slot of column ``j`` in row ``i`` (-1 if absent): a binary search by gid,
    the columns' order."""
    lo, hi = ptr[i], end[i]
    key = gid[j]
    while lo < hi:
        mid = (lo + hi) // 2
        if gid[col[mid]] < key:
            lo = mid + 1
        else:
            hi = mid
    if lo < end[i] and col[lo] == j:
        return lo
    return -1


@njit(cache=True)
def _average_owned(ptr, end, col, own, volume, val, vptr, rows, n_owned, gid, hit):
    """The touched ``rows``: their slots restart from their own weights, and each pair
    with an owned row takes the mean conductance, written into both rows (a pair with
    a ghost is finished by :func:`_incoming`). ``own`` is aligned with ``col``, row
    ``i``'s weights in ``val`` start at ``vptr[i]``."""
    for n in range(rows.shape[0]):
        i = rows[n]
        hit[i] = True
        for k in range(ptr[i], end[i]):
            j = col[k]
            v = vptr[i] + k - ptr[i]
            if j >= n_owned:
                val[v] = own[k]
                continue
            m = _slot_of(ptr, end, col, j, i, gid)
            if m < 0:  # row j does not list i (it is not updated): i keeps its own weight
                val[v] = own[k]
                continue
            g = 0.5 * (volume[i] * own[k] + volume[j] * own[m])
            val[v] = g / volume[i]
            val[vptr[j] + m - ptr[j]] = g / volume[j]
            hit[j] = True


@njit(cache=True)
def _outgoing(ptr, end, col, own, volume, send, start, stop, touched, out):
    """The own conductances a peer needs: ``(position of the row in send, position of the
    column in the peer's block, V_j w_jc)`` for the rows sent to the peer and their
    columns in the peer's ghost block, where either side was touched."""
    used = 0
    for a in range(send.shape[0]):
        j = send[a]
        for k in range(ptr[j], end[j]):
            c = col[k]
            if start <= c < stop and (touched[j] or touched[c]):
                out[used, 0] = a
                out[used, 1] = c - start
                out[used, 2] = volume[j] * own[k]
                used += 1
    return used


@njit(cache=True)
def _incoming(ptr, end, col, own, volume, val, vptr, send, start, got, gid, hit):
    """A peer's own conductances into the mean conductance of the pairs they close. The
    peer wrote ``(a, c, V_j w_jc)`` with ``a`` its row's position in its send list to
    us (so our ghost ``start + a``) and ``c`` its column's position in its block of our
    particles (so our owned particle ``send[c]``, our send list to it)."""
    for n in range(got.shape[0]):
        i = send[int(got[n, 1])]
        k = _slot_of(ptr, end, col, i, start + int(got[n, 0]), gid)
        if k >= 0:
            val[vptr[i] + k - ptr[i]] = 0.5 * (volume[i] * own[k] + got[n, 2]) / volume[i]
            hit[i] = True

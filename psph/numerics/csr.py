"""Kernels on CSR rows with a used length, ``col[ptr[i]:end[i]]``, for the operator.

A row can shrink in place (removed neighbours are dropped), so each row has its own end
``end[i] <= ptr[i + 1]``. These functions gather, compact, scatter, match and multiply
such rows; :mod:`psph.numerics.operator` puts them together.
"""

from __future__ import annotations

import numpy as np
from numba import njit


def concatenated_ranges(starts, stops):
    """``concatenate([arange(a, b) for a, b in zip(starts, stops)])``, vectorised, with
    the index of the range each element came from: ``(values, owner)``."""
    lengths = np.asarray(stops) - np.asarray(starts)
    first = np.cumsum(lengths) - lengths
    values = np.repeat(np.asarray(starts) - first, lengths) + np.arange(int(lengths.sum()))
    return values, np.repeat(np.arange(lengths.shape[0]), lengths)


def row_slots(ptr, rows):
    return concatenated_ranges(ptr[rows], ptr[rows + 1])[0]


def compact(ptr, col, active_rows, copy=True):
    """The rows of ``active_rows`` (the others emptied). With every row active, the
    arrays themselves unless ``copy`` (rows shrink in place later: a caller that keeps
    its list needs a copy; the set-up, which drops it, does not)."""
    if active_rows.all():
        return (ptr.copy(), col.copy()) if copy else (ptr, col)
    lengths = np.diff(ptr) * active_rows
    new_ptr = np.zeros_like(ptr)
    np.cumsum(lengths, out=new_ptr[1:])
    keep = np.repeat(active_rows, np.diff(ptr))
    return new_ptr, np.ascontiguousarray(col[keep])


@njit(cache=True)
def compact_rows(ptr, end, col, rows, alive):
    """Move the live columns of each row to its front (order kept) and shorten it."""
    for n in range(rows.shape[0]):
        i = rows[n]
        k = ptr[i]
        for m in range(ptr[i], end[i]):
            j = col[m]
            if alive[j]:
                col[k] = j
                k += 1
        end[i] = k


def gather_rows(ptr, end, col, rows, n_rows):
    """A CSR over all ``n_rows`` in which only ``rows`` are non-empty (for re-assembly)."""
    lengths = np.zeros(n_rows, dtype=np.int64)
    lengths[rows] = end[rows] - ptr[rows]
    sub_ptr = np.zeros(n_rows + 1, dtype=np.int64)
    np.cumsum(lengths, out=sub_ptr[1:])
    sub_col = np.empty(int(sub_ptr[-1]), dtype=col.dtype)
    copy_rows(ptr, col, sub_ptr, sub_col, rows)
    return sub_ptr, sub_col


@njit(cache=True)
def copy_rows(ptr, col, sub_ptr, sub_col, rows):
    for n in range(rows.shape[0]):
        i = rows[n]
        for k in range(sub_ptr[i + 1] - sub_ptr[i]):
            sub_col[sub_ptr[i] + k] = col[ptr[i] + k]


@njit(cache=True)
def scatter_rows(sub_ptr, sub_val, ptr, val, rows):
    for n in range(rows.shape[0]):
        i = rows[n]
        for k in range(sub_ptr[i + 1] - sub_ptr[i]):
            val[ptr[i] + k] = sub_val[sub_ptr[i] + k]


@njit(cache=True)
def gershgorin(ptr, end, vptr, val, uses_template, t, rows):
    bound = 0.0
    for n in range(rows.shape[0]):
        i = rows[n]
        s = 0.0
        a = 0.0
        length = end[i] - ptr[i]
        if uses_template[i]:
            for m in range(length):
                s += t[m]
                a += abs(t[m])
        else:
            for m in range(vptr[i], vptr[i] + length):
                s += val[m]
                a += abs(val[m])
        bound = max(bound, abs(s) + a)
    return bound


@njit(cache=True)
def match_rows(ptr, end, w, wptr, rows, t, tolerance, uses_template):
    """Mark in ``uses_template`` those of ``rows`` whose weights (row ``i``'s from
    ``w[wptr[i]]`` on) are as many as the template ``t``'s, each within ``tolerance``."""
    m = t.shape[0]
    for n in range(rows.shape[0]):
        i = rows[n]
        if end[i] - ptr[i] != m:
            continue
        k0 = wptr[i]
        ok = True
        for k in range(m):
            if not abs(w[k0 + k] - t[k]) <= tolerance:
                ok = False
                break
        if ok:
            uses_template[i] = True


@njit(cache=True)
def fill_rows(ptr, end, vptr, val, rows, t):
    """The template's weights into the storage of ``rows``."""
    for n in range(rows.shape[0]):
        i = rows[n]
        for k in range(end[i] - ptr[i]):
            val[vptr[i] + k] = t[k]


@njit(cache=True)
def move_rows(ptr, end, vptr, val, rows, new_vptr, new_val):
    """The weights of ``rows`` from ``val`` at ``vptr`` to ``new_val`` at ``new_vptr``."""
    for n in range(rows.shape[0]):
        i = rows[n]
        for k in range(end[i] - ptr[i]):
            new_val[new_vptr[i] + k] = val[vptr[i] + k]


@njit(cache=True)
def slot_weights(ptr, end, vptr, val, uses_template, t, out):
    """Every row's weights at its slots (``out`` aligned with the columns)."""
    for i in range(end.shape[0]):
        for k in range(end[i] - ptr[i]):
            out[ptr[i] + k] = t[k] if uses_template[i] else val[vptr[i] + k]


@njit(cache=True)
def product(rows, starts, stops, col, vptr, val, uses_template, t, x, out, scale):
    # Unsigned indices (col is viewed as uint32) spare every load a negative-index
    # wrap-around check: 1.3 instead of 0.6 G nonzeros/s on one core here. Four partial
    # sums break the add chain; their order depends only on the row's column order
    # (global-id order), so results stay independent of the rank count. A uses_template row
    # reads its weights from the template t (in cache), the others from their storage in
    # val (from vptr[i] on): the same values into the same partial sums as one array of
    # weights per slot, so the same bits. The two loops stay separate: one loop over a
    # weight array chosen per row was 5 to 10% slower (203k FMFS with template rows: 12.6
    # against 11.6 ms on 1 rank, 6.65 against 6.32 ms on 2). Row rows[n] lists
    # col[starts[n]:stops[n]]: the operator's own arrays, or a packed copy of the rows that
    # are not stencil rows (psph.numerics.stencil_rows, whose sweep does the others).
    one = np.uint64(1)
    two = np.uint64(2)
    three = np.uint64(3)
    four = np.uint64(4)
    zero = np.uint64(0)
    for n in range(rows.shape[0]):
        i = rows[n]
        xi = x[i]
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        s3 = 0.0
        k = np.uint64(starts[n])
        stop = np.uint64(stops[n])
        if uses_template[i]:
            m = zero
            while k + four <= stop:
                s0 += t[m] * (x[col[k]] - xi)
                s1 += t[m + one] * (x[col[k + one]] - xi)
                s2 += t[m + two] * (x[col[k + two]] - xi)
                s3 += t[m + three] * (x[col[k + three]] - xi)
                k += four
                m += four
            while k < stop:
                s0 += t[m] * (x[col[k]] - xi)
                k += one
                m += one
        elif k < stop:
            v = np.uint64(vptr[i])
            while k + four <= stop:
                s0 += val[v] * (x[col[k]] - xi)
                s1 += val[v + one] * (x[col[k + one]] - xi)
                s2 += val[v + two] * (x[col[k + two]] - xi)
                s3 += val[v + three] * (x[col[k + three]] - xi)
                k += four
                v += four
            while k < stop:
                s0 += val[v] * (x[col[k]] - xi)
                k += one
                v += one
        out[i] = scale * ((s0 + s1) + (s2 + s3))


@njit(cache=True)
def rows_with_marked_column(ptr, end, col, marked):
    """Which rows list a column that ``marked`` (bool over the columns) flags."""
    out = np.zeros(end.shape[0], dtype=np.bool_)
    for i in range(end.shape[0]):
        for k in range(ptr[i], end[i]):
            if marked[col[k]]:
                out[i] = True
                break
    return out


@njit(cache=True)
def ghost_rows(ptr, end, col, n_owned, out_ptr):
    """Fill ``out_ptr`` (n_ghost + 1) and return the rows listing each ghost, in row
    order (the order of a stable sort by ghost)."""
    n_ghost = out_ptr.shape[0] - 1
    for i in range(end.shape[0]):
        for k in range(ptr[i], end[i]):
            g = np.int64(col[k]) - n_owned
            if 0 <= g < n_ghost:
                out_ptr[g + 1] += 1
    for g in range(n_ghost):
        out_ptr[g + 1] += out_ptr[g]
    fill = out_ptr[:-1].copy()
    owners = np.empty(out_ptr[n_ghost], dtype=np.int64)
    for i in range(end.shape[0]):
        for k in range(ptr[i], end[i]):
            g = np.int64(col[k]) - n_owned
            if 0 <= g < n_ghost:
                owners[fill[g]] = i
                fill[g] += 1
    return owners


@njit(cache=True)
def neighbours_of(ptr, end, col, rows, n_owned):
    """Sorted unique owned particles in the rows ``rows`` (with the rows themselves)."""
    total = rows.shape[0]
    for m in range(rows.shape[0]):
        total += end[rows[m]] - ptr[rows[m]]
    out = np.empty(total, dtype=np.int64)
    n = 0
    for m in range(rows.shape[0]):
        i = rows[m]
        out[n] = i
        n += 1
        for k in range(ptr[i], end[i]):
            if col[k] < n_owned:
                out[n] = col[k]
                n += 1
    return np.unique(out[:n])

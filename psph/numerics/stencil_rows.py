"""Template rows at fixed index offsets: a product that reads no column indices.

On the box's lattice the local particles are stored in global-id order (x fastest), so
a bulk row ``i`` lists its neighbours at ``i + off[m]``, the same offsets ``off`` for
every such row, and carries the template's weights ``t``. Those *stencil rows* need
neither their columns nor any per-row data: their product is a convolution along the
local index,

    ``out[i] = scale * sum_m t[m] (x[i + off[m]] - x[i])``,

which :func:`sweep` vectorises across consecutive rows. Each row keeps the operation
order of :func:`psph.numerics.csr.product` (four partial sums, slot ``m`` into sum ``m % 4``
while four slots remain, the rest into the first, summed as ``(s0 + s1) + (s2 + s3)``),
so a stencil row gives the same bits as the CSR product of its row: results stay
independent of the rank count, and of which rows are stencil rows.

:func:`sweep` runs over the whole index range ``[lo, hi)`` from the first stencil row
to the last (every index in it reads only local values, by the offsets of those two
rows), in strips of :data:`STRIP` rows; the CSR product then overwrites the rows that
are not stencil rows, from a packed copy of their columns (so that it streams them:
12.1 against 15.7 to 16.2 ms for those rows at 1.6M on 2 ranks), a block of
:data:`BLOCK` swept rows at a time (:func:`interleaved`). It is used only where there
are :data:`MIN_ROWS` stencil rows or more, filling at least :data:`MIN_FILL` of that
range (the box; a mesh part's masked lattice has no fixed offsets). A row that leaves the template
(:meth:`psph.numerics.template_rows.WeightStorage.allocate`) leaves the stencil rows at once; a
new template makes them be found again. The columns of the stencil rows stay stored:
the neighbour queries of removal and labels read them.

tests/test_stencil.py checks that the product is bit for bit the CSR product, before
and after rows leave; ``benchmarks/bench_conduction.py`` times it.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from psph.numerics.csr import gather_rows, product

STRIP = 512
"""Rows a strip of :func:`sweep` holds partial sums for (4 x 512 doubles: 16 KB, in L1)."""

MIN_FILL = 0.5
"""Fewest stencil rows, as a fraction of the range they span, to use the sweep at all."""

MIN_ROWS = 64
"""Fewest stencil rows to use the sweep at all (a jittered cloud has one: the template's)."""

BLOCK = 16384
"""Rows of the sweep after which :func:`interleaved` multiplies the other rows among them
(the field values around them are still in cache): at 1.6M on 2 ranks 0.96 of the time of
the two passes one after the other (median of 15 alternated rounds, quartiles 0.93 and
0.98); blocks of 2048 to 131072 rows gave 0.92 to 0.96 in an earlier comparison."""

REPACK = 0.125
"""Rows changed since the copy of the other rows' columns, as a fraction of its rows, at
which it is made again."""


class Stencil:
    """The stencil rows of an operator: ``flags`` (bool per row), ``off`` (the offsets,
    in slot order), the range ``[lo, hi)`` that :func:`sweep` covers (empty: none); and
    the other rows, for the CSR product: while there are stencil rows, a packed copy of
    their columns (``rest``: rows, starts, stops, columns; contiguous, so that the product
    streams them), with the rows changed since (``extra``) read from the operator's own
    arrays, until there are :data:`REPACK` times as many; without, the operator's arrays."""

    def __init__(self, op):
        n = op.n_rows
        self.flags = np.zeros(n, dtype=np.bool_)
        self.off = np.zeros(0, dtype=np.int64)
        self.lo = self.hi = self.count = self.reach = 0
        self.acc = np.zeros(4 * STRIP)
        self.rest, self.every = None, None
        self._in_extra = np.zeros(n, dtype=np.bool_)  # the rows changed since the packing
        self._extra, self._n_extra = np.zeros(0, dtype=np.int64), 0  # sorted list, its size
        self.dirty = True  # packed at the first product
        sharing = np.flatnonzero(op.uses_template)
        if sharing.size == 0 or op.template.size == 0:
            return
        best = None  # the offsets of a bulk row: try three template rows, keep the best
        for q in (2, 1, 3):
            row = int(sharing[(q * sharing.size) // 4])
            off = op.col[op.ptr[row]:op.end[row]].astype(np.int64) - row
            flags = np.zeros(n, dtype=np.bool_)
            find(op.ptr, op.end, op.col, op.uses_template, off, flags)
            count = int(np.count_nonzero(flags))
            if best is None or count > best[0]:
                best = (count, off, flags)
            if count >= 0.9 * sharing.size:
                break
        self.count, self.off, self.flags = best
        self._span()

    def _span(self):
        """The sweep's range from the flags, or none where too few rows are left in it."""
        rows = np.flatnonzero(self.flags)
        if rows.size >= MIN_ROWS and rows.size >= MIN_FILL * (rows[-1] + 1 - rows[0]):
            self.lo, self.hi = int(rows[0]), int(rows[-1]) + 1
            self.reach = self.hi + int(self.off.max())  # the field's length it reads up to
        else:
            self.flags[:] = False
            self.lo = self.hi = self.count = self.reach = 0

    def pack(self, op):
        """The other rows (not stencil rows) for the CSR product: a packed copy of their
        columns while there are stencil rows; none (the operator's arrays) otherwise."""
        self._in_extra[:] = False
        self._extra, self._n_extra = np.zeros(0, dtype=np.int64), 0
        self.rest, self.every, self.dirty = None, None, False
        if self.hi == self.lo:  # every row by the operator's arrays
            self.every = np.arange(op.n_rows, dtype=np.int64)
            return
        rows = np.flatnonzero(~self.flags)
        ptr, col = gather_rows(op.ptr, op.end, op.col, rows, op.n_rows)
        self.rest = (rows, ptr[rows], ptr[rows + 1], col.view(np.uint32))

    def changed(self, op, rows):
        """``rows`` get other columns (or lose them: rebuilt, emptied): the CSR product
        reads them from the operator's arrays from now on."""
        if self.rest is None or self.rest[0].size == 0:
            return
        packed, starts, stops, _ = self.rest
        rows = np.asarray(rows, dtype=np.int64)
        at = np.minimum(np.searchsorted(packed, rows), packed.size - 1)
        mine = at[packed[at] == rows]
        stops[mine] = starts[mine]  # empty there; the extra rows overwrite them
        self._add_extra(packed[mine])

    def _add_extra(self, rows):
        """``rows`` are read from the operator's arrays until the next packing, which is
        due once they are :data:`REPACK` times the packed rows (a mask, not a growing
        sorted union: 8.2 s of a 1.6M run's loop went to ``np.union1d`` here)."""
        fresh = np.unique(rows[~self._in_extra[rows]])
        if fresh.size:
            self._in_extra[fresh] = True
            self._n_extra += fresh.size
            self._extra = None  # listed again when the product needs it
        if self.rest is not None and self._n_extra > REPACK * self.rest[0].size:
            self.dirty = True  # packed again at the next product: the columns change now

    @property
    def extra(self) -> np.ndarray:
        """The rows changed since the packing (sorted), which the product reads from the
        operator's arrays."""
        if self._extra is None:
            self._extra = np.flatnonzero(self._in_extra)
        return self._extra

    @property
    def rows(self) -> int:
        """How many rows are stencil rows (kept as they leave)."""
        return self.count

    def leave(self, op, rows):
        """``rows`` are stencil rows no more (their weights or columns change): the CSR
        product does them, from the operator's arrays; the range shrinks, or the sweep
        stops, once too few are left in it."""
        if self.count == 0:
            return
        rows = np.asarray(rows, dtype=np.int64)
        leaving = rows[self.flags[rows]]
        self.count -= leaving.size
        self.flags[rows] = False
        self._add_extra(leaving)
        if self.count < MIN_ROWS or self.count < MIN_FILL * (self.hi - self.lo):
            self._span()
            self.dirty = True

    def apply(self, op, x, out, scale):
        """``out = scale * lap(x)``: the sweep over ``[lo, hi)`` in blocks of :data:`BLOCK`
        rows, each followed by the packed other rows among them (over what the sweep wrote
        there), then the extra ones; the same result as :meth:`swept` then :meth:`others`,
        bit for bit."""
        if self.dirty:
            self.pack(op)
        if self.rest is None:
            self.others(op, x, out, scale)
            return
        self._check(op, x)
        rows, starts, stops, packed = self.rest
        interleaved(self.lo, self.hi, self.off, op.template, x, out, scale, self.acc, rows,
                    starts, stops, packed, op.vptr, op.val, op.uses_template, BLOCK)
        self._changed_rows(op, x, out, scale)

    def _check(self, op, x):
        t = op.template
        if x.shape[0] < self.reach or t.shape[0] != self.off.shape[0]:
            raise ValueError(f"the sweep reads {self.reach} field values with "
                             f"{self.off.shape[0]} weights; got {x.shape[0]} and "
                             f"{t.shape[0]}")

    def swept(self, op, x, out, scale):
        """The sweep over ``[lo, hi)`` (every row there, as a stencil row)."""
        if self.hi > self.lo:
            self._check(op, x)
            sweep(self.lo, self.hi, self.off, op.template, x, out, scale, self.acc)

    def others(self, op, x, out, scale):
        """The rows that are not stencil rows, by their columns: the packed ones, then
        the extra ones (changed since) from the operator's arrays."""
        if self.dirty:
            self.pack(op)
        col = op.col.view(np.uint32)
        if self.rest is None:  # no stencil rows: every row from the operator's arrays
            product(self.every, op.ptr[:-1], op.end, col, op.vptr, op.val, op.uses_template,
                    op.template, x, out, scale)
            return
        rows, starts, stops, packed = self.rest
        product(rows, starts, stops, packed, op.vptr, op.val, op.uses_template, op.template, x,
                out, scale)
        self._changed_rows(op, x, out, scale)

    def _changed_rows(self, op, x, out, scale):
        """The rows changed since the packed copy, from the operator's arrays."""
        extra = self.extra
        if extra.size:
            product(extra, op.ptr[extra], op.end[extra], op.col.view(np.uint32), op.vptr,
                    op.val, op.uses_template, op.template, x, out, scale)


@njit(cache=True)
def find(ptr, end, col, uses_template, off, flags):
    """Flag the template rows whose columns are ``i + off`` (all of them, in order)."""
    n = end.shape[0]
    m = off.shape[0]
    for i in range(n):
        good = uses_template[i] and end[i] - ptr[i] == m
        if good:
            for k in range(m):
                if np.int64(col[ptr[i] + k]) - i != off[k]:
                    good = False
                    break
        flags[i] = good


@njit(cache=True)
def interleaved(lo, hi, off, t, x, out, scale, acc, rows, starts, stops, col, vptr, val,
                uses_template, block):
    """The sweep over ``[lo, hi)`` and the CSR product of ``rows`` (sorted; their columns
    ``col[starts[n]:stops[n]]``), a block of ``block`` rows of the sweep, then the rows
    among them; the rows before ``lo`` first, those from ``hi`` on last."""
    p = np.searchsorted(rows, lo)
    product(rows[:p], starts[:p], stops[:p], col, vptr, val, uses_template, t, x, out, scale)
    for a in range(lo, hi, block):
        b = min(a + block, hi)
        sweep(a, b, off, t, x, out, scale, acc)
        q = np.searchsorted(rows, b)
        product(rows[p:q], starts[p:q], stops[p:q], col, vptr, val, uses_template, t, x, out,
                scale)
        p = q
    product(rows[p:], starts[p:], stops[p:], col, vptr, val, uses_template, t, x, out, scale)


@njit(cache=True)
def sweep(lo, hi, off, t, x, out, scale, acc):
    """``out[i]`` for every ``i`` in ``[lo, hi)`` as a stencil row (see the module
    docstring). The inner loops run along consecutive rows (vectorised); each takes
    sixteen or eight slots at a time into the four partial sums, then one, in slot
    order."""
    n_slots = off.shape[0]
    main = n_slots - n_slots % 4
    main8 = main - main % 8
    main16 = main - main % 16
    width = acc.shape[0] // 4
    one = np.uint64(1)
    s0 = acc[0:width]
    s1 = acc[width:2 * width]
    s2 = acc[2 * width:3 * width]
    s3 = acc[3 * width:4 * width]
    for a in range(lo, hi, width):
        uw = np.uint64(min(width, hi - a))
        ua = np.uint64(a)
        acc[:] = 0.0
        for m in range(0, main16, 16):
            t0, t1, t2, t3 = t[m], t[m + 1], t[m + 2], t[m + 3]
            t4, t5, t6, t7 = t[m + 4], t[m + 5], t[m + 6], t[m + 7]
            t8, t9, t10, t11 = t[m + 8], t[m + 9], t[m + 10], t[m + 11]
            t12, t13, t14, t15 = t[m + 12], t[m + 13], t[m + 14], t[m + 15]
            o0, o1, o2, o3 = (np.uint64(a + off[m]), np.uint64(a + off[m + 1]),
                              np.uint64(a + off[m + 2]), np.uint64(a + off[m + 3]))
            o4, o5, o6, o7 = (np.uint64(a + off[m + 4]), np.uint64(a + off[m + 5]),
                              np.uint64(a + off[m + 6]), np.uint64(a + off[m + 7]))
            o8, o9, o10, o11 = (np.uint64(a + off[m + 8]), np.uint64(a + off[m + 9]),
                                np.uint64(a + off[m + 10]), np.uint64(a + off[m + 11]))
            o12, o13, o14, o15 = (np.uint64(a + off[m + 12]), np.uint64(a + off[m + 13]),
                                  np.uint64(a + off[m + 14]), np.uint64(a + off[m + 15]))
            r = np.uint64(0)
            while r < uw:
                xi = x[ua + r]
                s0[r] = ((((s0[r] + t0 * (x[o0 + r] - xi)) + t4 * (x[o4 + r] - xi))
                          + t8 * (x[o8 + r] - xi)) + t12 * (x[o12 + r] - xi))
                s1[r] = ((((s1[r] + t1 * (x[o1 + r] - xi)) + t5 * (x[o5 + r] - xi))
                          + t9 * (x[o9 + r] - xi)) + t13 * (x[o13 + r] - xi))
                s2[r] = ((((s2[r] + t2 * (x[o2 + r] - xi)) + t6 * (x[o6 + r] - xi))
                          + t10 * (x[o10 + r] - xi)) + t14 * (x[o14 + r] - xi))
                s3[r] = ((((s3[r] + t3 * (x[o3 + r] - xi)) + t7 * (x[o7 + r] - xi))
                          + t11 * (x[o11 + r] - xi)) + t15 * (x[o15 + r] - xi))
                r += one
        for m in range(main16, main8, 8):
            t0, t1, t2, t3 = t[m], t[m + 1], t[m + 2], t[m + 3]
            t4, t5, t6, t7 = t[m + 4], t[m + 5], t[m + 6], t[m + 7]
            o0, o1, o2, o3 = (np.uint64(a + off[m]), np.uint64(a + off[m + 1]),
                              np.uint64(a + off[m + 2]), np.uint64(a + off[m + 3]))
            o4, o5, o6, o7 = (np.uint64(a + off[m + 4]), np.uint64(a + off[m + 5]),
                              np.uint64(a + off[m + 6]), np.uint64(a + off[m + 7]))
            r = np.uint64(0)
            while r < uw:
                xi = x[ua + r]
                s0[r] = (s0[r] + t0 * (x[o0 + r] - xi)) + t4 * (x[o4 + r] - xi)
                s1[r] = (s1[r] + t1 * (x[o1 + r] - xi)) + t5 * (x[o5 + r] - xi)
                s2[r] = (s2[r] + t2 * (x[o2 + r] - xi)) + t6 * (x[o6 + r] - xi)
                s3[r] = (s3[r] + t3 * (x[o3 + r] - xi)) + t7 * (x[o7 + r] - xi)
                r += one
        for m in range(main8, n_slots):  # one slot at a time: its sum, the first past main
            q = m % 4 if m < main else 0
            s = acc[q * width:(q + 1) * width]
            tm = t[m]
            o = np.uint64(a + off[m])
            r = np.uint64(0)
            while r < uw:
                s[r] += tm * (x[o + r] - x[ua + r])
                r += one
        r = np.uint64(0)
        while r < uw:
            out[ua + r] = scale * ((s0[r] + s1[r]) + (s2[r] + s3[r]))
            r += one

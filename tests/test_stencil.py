"""Stencil rows: template rows whose neighbours lie at fixed index offsets are swept
along the local index without reading their columns. Given a sheet's operator, when the
product sweeps its stencil rows, then it gives bit for bit the CSR product of every row
(and so the dense product of tests/test_template.py), before and after rows leave the
template, and after a new template; on a jittered cloud no row is a stencil row."""

import numpy as np
import pytest

from psph.numerics import stencil_rows
from psph.numerics.csr import product
from test_template import lattice_operator, plain, sheet_operator


def csr_only(op, f, scale=1.0):
    """The product with no row swept: every row by its columns."""
    out = np.full(op.n_rows, np.nan)
    product(np.arange(op.n_rows), op.ptr[:-1], op.end, op.col.view(np.uint32), op.vptr,
            op.val, op.uses_template, op.template, f, out, scale)
    return out


def field(pos):
    return np.cos(0.4 * pos[:, 0]) + pos[:, 1] * pos[:, 2] + 0.01 * pos[:, 2] ** 3


def test_stencil_rows_are_the_bulk_template_rows_and_the_sweep_gives_the_same_bits():
    op, pos, vol, centre, surface = sheet_operator(True, n=(23, 21, 25))
    st = op.stencil
    # every template row away from the mirror faces lists its neighbours at fixed
    # offsets here (one rank, no ghosts): the stencil rows are the template rows
    assert st.rows == int(np.count_nonzero(op.uses_template)) > 0
    assert st.hi - st.lo > stencil_rows.STRIP  # more than one strip
    f = field(pos)
    got = op.apply(f, np.full(op.n_rows, np.nan), 0.37)
    assert got.tobytes() == csr_only(op, f, 0.37).tobytes()


def test_rows_that_leave_the_template_leave_the_stencil_rows():
    op, pos, vol, centre, surface = sheet_operator(True, n=(23, 21, 25))
    reference = plain(op)
    before = op.stencil.rows
    alive = np.ones(len(pos), dtype=np.bool_)
    alive[centre] = False
    rows = np.append(op.row(centre)[0], centre).astype(np.int64)
    assert op.stencil.flags[rows].all()
    for o in (op, reference):
        o.rebuild_rows(rows, pos, vol, alive, np.zeros(rows.size, dtype=np.bool_))
    assert not op.stencil.flags[rows].any()
    assert op.stencil.rows == np.count_nonzero(op.stencil.flags) == before - rows.size
    f = field(pos)
    got = op.apply(f, np.zeros(op.n_rows))
    assert got.tobytes() == csr_only(op, f).tobytes()
    assert got.tobytes() == reference.apply(f, np.zeros(op.n_rows)).tobytes()
    # a new template: the stencil rows are found again, among the new template rows
    other = np.flatnonzero(op.uses_template)[0]
    op.use_template(op.row(other)[1].copy())
    assert np.all(op.uses_template[op.stencil.flags])
    assert op.apply(f, np.zeros(op.n_rows)).tobytes() == csr_only(op, f).tobytes()


def test_a_jittered_cloud_has_no_stencil_rows():
    op, pos, vol, centre, bulk = lattice_operator("PSE", jitter=0.25)
    op.use_template(op.row(centre)[1].copy())
    assert op.stencil.rows == 0 and op.stencil.hi == op.stencil.lo
    f = field(pos)
    assert op.apply(f, np.zeros(op.n_rows)).tobytes() == csr_only(op, f).tobytes()


@pytest.mark.parametrize("n_slots", [1, 3, 4, 7, 8, 12, 16, 20, 27, 32, 39])
def test_the_sweep_is_the_csr_product_for_any_number_of_slots(n_slots):
    """Every branch of the sweep (sixteen, eight, four slots at a time, the rest) against
    the CSR product of rows listing ``i + off``, offsets in any order, values spread over
    seven decades (so that a changed order of the additions would show)."""
    rng = np.random.default_rng(n_slots)
    span = 50
    off = rng.permutation(rng.choice(np.arange(-span, span + 1), n_slots, replace=False))
    n = stencil_rows.STRIP + 300 + 2 * span
    lo, hi = span, n - span
    x = rng.standard_normal(n) * 10.0 ** rng.integers(-3, 4, n)
    t = rng.standard_normal(n_slots)
    lengths = np.where((np.arange(n) >= lo) & (np.arange(n) < hi), n_slots, 0)
    ptr = np.concatenate([[0], np.cumsum(lengths)])
    col = np.concatenate([i + off for i in range(lo, hi)]).astype(np.uint32)
    want = np.full(n, np.nan)
    product(np.arange(n), ptr[:-1], ptr[1:], col, np.full(n, -1), np.zeros(0), lengths > 0,
            t, x, want, 0.7)
    got = np.full(n, np.nan)
    stencil_rows.sweep(lo, hi, off.astype(np.int64), t, x, got, 0.7,
                       np.zeros(4 * stencil_rows.STRIP))
    assert got[lo:hi].tobytes() == want[lo:hi].tobytes()
    assert np.isnan(got[:lo]).all() and np.isnan(got[hi:]).all()  # nothing outside


def test_the_sweep_shrinks_and_stops_as_rows_leave():
    op, pos, vol, centre, surface = sheet_operator(True, n=(23, 21, 25))
    st = op.stencil
    rows = np.flatnonzero(st.flags)
    op.materialise(rows[: rows.size // 2])  # the first half leave: the range shrinks
    assert np.count_nonzero(st.flags) == st.rows == rows.size - rows.size // 2
    assert st.lo == rows[rows.size // 2]
    op.materialise(np.flatnonzero(st.flags)[stencil_rows.MIN_ROWS - 1:])  # too few: none
    assert st.rows == 0 and st.hi == st.lo
    f = field(pos)
    assert op.apply(f, np.zeros(op.n_rows)).tobytes() == csr_only(op, f).tobytes()
    op.use_template(op.template.copy())  # they join again: the stencil rows are found again
    assert op.stencil.rows == rows.size
    with pytest.raises(ValueError, match="field values"):  # a field too short to sweep
        op.apply(f[: op.stencil.reach - 1], np.zeros(op.n_rows))


def test_rebuilt_rows_leave_the_packed_copy_and_it_is_made_again():
    """The other rows' columns are a packed copy; a row rebuilt (its columns compacted, or
    emptied) is read from the operator's arrays until the copy is made again, after
    REPACK times its rows changed: the product stays the CSR product's, bit for bit."""
    op, pos, vol, centre, surface = sheet_operator(True, n=(23, 21, 25))
    f = field(pos)
    op.apply(f, np.zeros(op.n_rows))  # the copy is made at the first product
    st = op.stencil
    packed = st.rest[0].size
    alive = np.ones(len(pos), dtype=np.bool_)
    repacked = False
    for top in np.flatnonzero(surface)[::7]:  # surface rows lose a neighbour, one by one
        alive[top] = False
        rows = np.append(op.row(top)[0], top).astype(np.int64)
        op.rebuild_rows(rows, pos, vol, alive, surface[rows])
        got = op.apply(f, np.zeros(op.n_rows))
        assert got.tobytes() == csr_only(op, f).tobytes()
        repacked |= st.extra.size == 0 and st.rest is not None
    assert repacked and st.rest[0].size >= packed  # made again, with the rows that left


def test_rows_that_leave_the_stencil_are_packed_once_they_are_many():
    """Stencil rows that leave (materialised, 200 at a time, the range kept) are read
    from the operator's arrays until they are REPACK times the packed rows; then the copy
    is made again with them in it: the changed rows stay few, and the product exact."""
    op, pos, vol, centre, surface = sheet_operator(True, n=(31, 29, 33))
    f = field(pos)
    op.apply(f, np.zeros(op.n_rows))
    st = op.stencil
    packed = st.rest[0].size
    inner = np.flatnonzero(st.flags)[1:-1]  # the first and last stay: the range is kept
    lo, hi = st.lo, st.hi
    # 3000 rows leave: more than REPACK times the packed rows (1840 here), fewer than
    # would stop the sweep (3359: half the range must stay stencil rows)
    most = 0
    for a in range(0, 3000, 200):
        op.materialise(inner[a:a + 200])
        most = max(most, st.extra.size)
        assert op.apply(f, np.zeros(op.n_rows)).tobytes() == csr_only(op, f).tobytes()
    assert (st.lo, st.hi) == (lo, hi)
    assert packed < st.rest[0].size <= packed + 3000 - st.extra.size  # packed again
    assert most <= stencil_rows.REPACK * packed + 200


@pytest.mark.parametrize("block", [1, 97, 1000])
def test_the_interleaved_product_is_the_two_passes(monkeypatch, block):
    """The product sweeps a block of rows, then the other rows among them: with blocks
    of one row, of a few lattice lines and of several planes (the sheet's mirror faces
    put other rows before, inside and after the swept range), and after rows left."""
    monkeypatch.setattr(stencil_rows, "BLOCK", block)
    op, pos, vol, centre, surface = sheet_operator(True, n=(23, 21, 25))
    f = field(pos)
    st = op.stencil
    alive = np.ones(len(pos), dtype=np.bool_)
    alive[centre] = False
    for step in range(2):
        two = np.full(op.n_rows, np.nan)
        st.swept(op, f, two, 0.37)
        st.others(op, f, two, 0.37)
        rows = np.flatnonzero(~st.flags)
        assert rows[0] < st.lo and rows[-1] >= st.hi and np.any((rows > st.lo) & (rows < st.hi))
        got = op.apply(f, np.full(op.n_rows, np.nan), 0.37)
        assert got.tobytes() == two.tobytes() == csr_only(op, f, 0.37).tobytes()
        rows = np.append(op.row(centre)[0], centre).astype(np.int64)  # then rows leave
        op.rebuild_rows(rows, pos, vol, alive, np.zeros(rows.size, dtype=np.bool_))
        assert st.extra.size

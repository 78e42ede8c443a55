"""Stencil rows: template rows whose neighbours lie at fixed index offsets are swept
along the local index without reading their columns. Given a sheet's operator, when the
product sweeps its stencil rows, then it gives bit for bit the CSR product of every row
(and so the dense product of tests/test_template.py), before and after rows leave the
template, and after a new template; on a jittered cloud no row is a stencil row."""

import numpy as np

from psph import stencil_rows
from psph.csr import product
from test_template import lattice_operator, plain, sheet_operator


def csr_only(op, f, scale=1.0):
    """The product with no row swept: every row by its columns."""
    out = np.full(op.n_rows, np.nan)
    product(op.ptr, op.end, op.col.view(np.uint32), op.vptr, op.val, op.regular,
            op.template, f, out, scale, np.zeros(op.n_rows, dtype=np.bool_))
    return out


def field(pos):
    return np.cos(0.4 * pos[:, 0]) + pos[:, 1] * pos[:, 2] + 0.01 * pos[:, 2] ** 3


def test_stencil_rows_are_the_bulk_template_rows_and_the_sweep_gives_the_same_bits():
    op, pos, vol, centre, surface = sheet_operator(True, n=(23, 21, 25))
    st = op.stencil
    # every template row away from the mirror faces lists its neighbours at fixed
    # offsets here (one rank, no ghosts): the stencil rows are the template rows
    assert st.rows == int(np.count_nonzero(op.regular)) > 0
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
    assert not op.stencil.flags[rows].any() and op.stencil.rows == before - rows.size
    f = field(pos)
    got = op.apply(f, np.zeros(op.n_rows))
    assert got.tobytes() == csr_only(op, f).tobytes()
    assert got.tobytes() == reference.apply(f, np.zeros(op.n_rows)).tobytes()
    # a new template: the stencil rows are found again, among the new template rows
    other = np.flatnonzero(op.regular)[0]
    op.use_template(op.row(other)[1].copy())
    assert np.all(op.regular[op.stencil.flags])
    assert op.apply(f, np.zeros(op.n_rows)).tobytes() == csr_only(op, f).tobytes()


def test_a_jittered_cloud_has_no_stencil_rows():
    op, pos, vol, centre, bulk = lattice_operator("PSE", jitter=0.25)
    op.use_template(op.row(centre)[1].copy())
    assert op.stencil.rows == 0 and op.stencil.hi == op.stencil.lo
    f = field(pos)
    assert op.apply(f, np.zeros(op.n_rows)).tobytes() == csr_only(op, f).tobytes()

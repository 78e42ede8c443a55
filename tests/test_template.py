"""Template rows: on a lattice the bulk rows share one row's weights, and the product
reads them from that template. Given a lattice operator, when the bulk rows join the
template, then the operator is the same to 1e-12, the product gives the same bits as
the plain product over the stored weights, a rebuilt row leaves the template, and on a
jittered cloud no other row joins."""

import copy

import numpy as np
import pytest

from psph.lattice import Lattice
from psph.neighbors import build_neighbor_list
from psph.operator import TEMPLATE_TOLERANCE, assemble_operator


def lattice_operator(scheme, jitter=0.0, n=15):
    lattice = Lattice((0.0, 0.0, 0.0), (n - 1.0,) * 3, 1.0, jitter=jitter)
    pos, gid, _ = lattice.generate()
    vol = lattice.cell_volumes(gid)
    nl = build_neighbor_list(pos, len(pos), 3.0, gid)
    op = assemble_operator(pos, vol, nl, scheme, "wendland_quintic", 1.5, 1.0,
                           mirror=(lattice.lo, lattice.hi) if jitter == 0.0 else None)
    ijk = lattice.indices(gid)
    centre = int(np.flatnonzero((ijk == n // 2).all(axis=1))[0])
    bulk = np.all((ijk >= 3) & (ijk <= n - 4), axis=1)
    return op, pos, vol, centre, bulk


def plain(op):
    """The same operator with no template (every row reads its stored weights)."""
    other = copy.deepcopy(op)
    other.regular[:] = False
    return other


@pytest.mark.parametrize("scheme", ["PSE", "RKPM", "CSPM", "FMFS"])
def test_bulk_rows_join_the_template_with_their_own_weights_to_round_off(scheme):
    op, pos, vol, centre, bulk = lattice_operator(scheme)
    before = op.val.copy()
    joined = op.use_template(op.row(centre)[1].copy())
    assert op.regular[bulk].all() and joined >= bulk.sum()
    scale = np.abs(op.template).max()
    assert np.abs(op.val - before).max() <= TEMPLATE_TOLERANCE * scale
    f = np.sin(0.3 * pos[:, 0]) * np.cos(0.2 * pos[:, 1]) + pos[:, 2] ** 2
    np.testing.assert_array_equal(op.apply(f, np.zeros(len(f))),
                                  plain(op).apply(f, np.zeros(len(f))))


def test_a_rebuilt_row_leaves_the_template():
    op, pos, vol, centre, bulk = lattice_operator("FMFS")
    op.use_template(op.row(centre)[1].copy())
    alive = np.ones(len(pos), dtype=np.bool_)
    alive[centre] = False
    rows = np.append(op.row(centre)[0], centre).astype(np.int64)
    op.rebuild_rows(rows, pos, vol, alive, np.zeros(rows.size, dtype=np.bool_))
    assert not op.regular[rows].any()
    assert op.regular[bulk].sum() == bulk.sum() - rows.size
    f = pos[:, 0] * pos[:, 1] + 0.5 * pos[:, 2] ** 2
    lap = op.apply(f, np.zeros(len(f)))
    np.testing.assert_array_equal(lap, plain(op).apply(f, np.zeros(len(f))))
    assert lap[centre] == 0.0  # an empty row


def test_on_a_jittered_cloud_only_the_template_row_joins():
    op, pos, vol, centre, bulk = lattice_operator("FMFS", jitter=0.25)
    assert op.use_template(op.row(centre)[1].copy()) == 1
    assert op.regular[centre]

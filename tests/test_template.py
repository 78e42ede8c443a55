"""Template rows: on a lattice the bulk rows share one row's weights, and the product
reads them from that template; they store no weights of their own, and the set-up's
assembly skips the rows with the template's geometry. Given a lattice operator, when
the bulk rows join the template, then the operator is the same to 1e-12, the product
gives the same bits as the plain product over weights stored for every row, a rebuilt
or re-coupled row leaves the template and gets storage, the template rows' slots take
no memory, the assembly that skips rows gives bit for bit the operator that assembling
every row and matching gives, and on a jittered cloud no other row joins."""

import copy

import numpy as np
import pytest

from psph.numerics import template_rows
from psph.numerics.coupling import row_sets
from psph.numerics.lattice import Lattice
from psph.numerics.neighbours import build_neighbor_list
from psph.numerics.operator import TEMPLATE_TOLERANCE, assemble_operator
from psph.parallel import world

SELF = world().split(world().rank)


def lattice_case(jitter=0.0, n=15, h=1.5):
    lattice = Lattice((0.0, 0.0, 0.0), (n - 1.0,) * 3, 1.0, jitter=jitter)
    pos, gid, _ = lattice.generate()
    vol = lattice.cell_volumes(gid)
    ijk = lattice.indices(gid)
    centre = int(np.flatnonzero((ijk == n // 2).all(axis=1))[0])
    mirror = (lattice.lo, lattice.hi) if jitter == 0.0 else None
    return lattice, pos, gid, vol, ijk, centre, mirror


def lattice_operator(scheme, jitter=0.0, n=15):
    lattice, pos, gid, vol, ijk, centre, mirror = lattice_case(jitter, n)
    nl = build_neighbor_list(pos, len(pos), 3.0, gid, lattice)
    op = assemble_operator(pos, vol, nl, scheme, "wendland_quintic", 1.5, 1.0, mirror=mirror)
    bulk = np.all((ijk >= 3) & (ijk <= n - 4), axis=1)
    return op, pos, vol, centre, bulk


def plain(op):
    """The same operator with no template (every row reads its own stored weights)."""
    other = copy.deepcopy(op)
    other.materialise(np.arange(other.n_rows))
    assert not other.uses_template.any()
    return other


def sheet_operator(template, n=(13, 15, 11), h=1.25, scheme="FMFS", coupling="pairs",
                   **kw):
    """A sheet-like operator: the faces' rows on PSE (surface rows), the others on
    ``scheme``, cross pairs coupled, mirror walls; with ``template``, the set-up's
    assembly with the centre row as the template."""
    lattice = Lattice((0.0, 0.0, 0.0), tuple(float(k - 1) for k in n), 1.0)
    pos, gid, on_face = lattice.generate()
    vol = lattice.cell_volumes(gid)
    ijk = lattice.indices(gid)
    surface = on_face | (ijk[:, 2] >= n[2] - 2)  # the top two layers too, as after removal
    centre = int(np.flatnonzero((ijk == np.array(n) // 2).all(axis=1))[0])
    nl = build_neighbor_list(pos, len(pos), 2.0 * h, gid, lattice)
    op = assemble_operator(pos, vol, nl, scheme, "wendland_quintic", h, 1.0,
                           surface_rows=surface, mirror=(lattice.lo, lattice.hi),
                           coupling_rule=coupling,
                           column_set=row_sets(None, surface),
                           template=(centre, SELF) if template else None, **kw)
    if not template:
        op.use_template(op.row(centre)[1].copy())
    return op, pos, vol, centre, surface


def assert_same_operator(a, b):
    np.testing.assert_array_equal(a.uses_template, b.uses_template)
    np.testing.assert_array_equal(a.template, b.template)
    assert a.weights().tobytes() == b.weights().tobytes()
    np.testing.assert_array_equal(a.fallback, b.fallback)
    np.testing.assert_array_equal(a.end, b.end)
    np.testing.assert_array_equal(a.col, b.col)


@pytest.mark.parametrize("scheme", ["PSE", "RKPM", "CSPM", "FMFS"])
def test_bulk_rows_join_the_template_with_their_own_weights_to_round_off(scheme):
    op, pos, vol, centre, bulk = lattice_operator(scheme)
    before = op.weights()
    joined = op.use_template(op.row(centre)[1].copy())
    assert op.uses_template[bulk].all() and joined >= bulk.sum()
    scale = np.abs(op.template).max()
    assert np.abs(op.weights() - before).max() <= TEMPLATE_TOLERANCE * scale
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
    assert not op.uses_template[rows].any()
    assert op.uses_template[bulk].sum() == bulk.sum() - rows.size
    f = pos[:, 0] * pos[:, 1] + 0.5 * pos[:, 2] ** 2
    lap = op.apply(f, np.zeros(len(f)))
    np.testing.assert_array_equal(lap, plain(op).apply(f, np.zeros(len(f))))
    assert lap[centre] == 0.0  # an empty row


def test_on_a_jittered_cloud_only_the_template_row_joins():
    op, pos, vol, centre, bulk = lattice_operator("FMFS", jitter=0.25)
    assert op.use_template(op.row(centre)[1].copy()) == 1
    assert op.uses_template[centre]


@pytest.mark.parametrize("h", [1.25, 1.5])
@pytest.mark.parametrize("sample", [template_rows.SAMPLE, 1])
def test_the_assembly_that_skips_template_rows_gives_the_same_operator_bit_for_bit(h, sample,
                                                                                   monkeypatch):
    monkeypatch.setattr(template_rows, "SAMPLE", sample)
    full, pos, vol, centre, surface = sheet_operator(False, h=h)
    fast, *_ = sheet_operator(True, h=h)
    assert 0 < np.count_nonzero(fast.uses_template) < fast.n_rows
    assert_same_operator(full, fast)
    f = np.sin(0.3 * pos[:, 0]) * np.cos(0.2 * pos[:, 1]) + pos[:, 2] ** 2
    assert (fast.apply(f, np.zeros(len(f))).tobytes()
            == plain(full).apply(f, np.zeros(len(f))).tobytes())
    assert fast.stability_bound() == plain(full).stability_bound()
    # every row that joins by its geometry is one that assembling it would make join
    like = template_rows.like_template(fast, pos, vol, np.arange(fast.n_rows),
                                       {**_template_of(full, pos, vol, centre)})
    assert like.sum() > 0 and full.uses_template[like].all()
    assembled = ~fast.uses_template
    np.testing.assert_array_equal(fast.cond[assembled], full.cond[assembled])
    assert np.all(np.abs(fast.cond - full.cond) <= 1e-12 * full.cond)


def _template_of(op, pos, vol, centre):
    cols = op.row(centre)[0].astype(np.int64)
    return {"weights": op.row(centre)[1], "disp": pos[centre] - pos[cols], "vol": vol[cols],
            "sets": op.column_set[cols], "self_vol": float(vol[centre]),
            "self_set": int(op.column_set[centre]), "surface": False}


def test_a_row_like_the_template_that_is_not_makes_every_such_row_assembled(monkeypatch):
    """The safety net: if a row that joins by its geometry does not match when it is
    assembled (here every row is said to have the template's geometry), every such row
    is assembled and matched, and the operator is the plain assembly's."""
    monkeypatch.setattr(template_rows, "like_template",
                        lambda op, positions, volume, rows, t: np.ones(rows.size, np.bool_))
    full, *_ = sheet_operator(False)
    fast, *_ = sheet_operator(True)
    assert_same_operator(full, fast)


def test_template_rows_store_no_weights():
    op, pos, vol, centre, surface = sheet_operator(True, n=(21, 21, 21))
    lengths = op.end - op.ptr[:-1]
    stored = int(lengths[~op.uses_template].sum())
    assert op.used == stored and stored < 0.8 * op.nnz
    assert np.all(op.vptr[op.uses_template] == -1)
    # the assembly reserved room for the rows it assembled, no more (the checked ones)
    assert op.val.nbytes <= 8 * (stored + op.nnz // template_rows.SAMPLE + lengths.max())
    op.pack()
    assert op.val.nbytes == 8 * stored
    # a slot of a template row costs its column index only (4 B), the others 12 B
    assert op.val.nbytes + op.col.nbytes == 4 * (op.nnz - stored) + 12 * stored


def test_weights_stored_for_every_row_give_the_same_product_bit_for_bit():
    """The product over the compact storage against a plain CSR product over the dense
    (per-slot) weights, summed in the same order (four partial sums over the groups of
    four slots, the rest into the first)."""
    op, pos, vol, centre, surface = sheet_operator(True)
    w = op.weights()
    f = np.cos(0.4 * pos[:, 0]) + pos[:, 1] * pos[:, 2]
    got = op.apply(f, np.zeros(len(f)))
    for i in range(op.n_rows):
        s = [0.0] * 4
        length = op.end[i] - op.ptr[i]
        for m, k in enumerate(range(op.ptr[i], op.end[i])):
            s[m % 4 if m < length - length % 4 else 0] += w[k] * (f[op.col[k]] - f[i])
        assert got[i] == (s[0] + s[1]) + (s[2] + s[3])


def test_rebuilt_and_recoupled_template_rows_get_storage():
    op, pos, vol, centre, surface = sheet_operator(True, n=(21, 21, 21))
    reference = plain(op)
    alive = np.ones(len(pos), dtype=np.bool_)
    alive[centre] = False
    rows = np.append(op.row(centre)[0], centre).astype(np.int64)
    assert op.uses_template[rows].all()
    used = op.used
    for o in (op, reference):
        o.rebuild_rows(rows, pos, vol, alive, np.zeros(rows.size, dtype=np.bool_))
    assert not op.uses_template[rows].any() and np.all(op.vptr[rows] >= 0)
    assert op.used == used + int(np.sum(op.end[rows] - op.ptr[rows]))
    assert op.weights().tobytes() == reference.weights().tobytes()
    # a re-coupled template row starts from the template's weights: a neighbour of a
    # template row turns surface, the row's cross pair takes the pair scheme's weight
    other = np.flatnonzero(op.uses_template)[0]
    before = op.row(other)[1].copy()
    neighbour = op.row(other)[0][0]
    for o in (op, reference):
        o.column_set[neighbour] = 1
        o.recouple(np.array([other]), pos, vol)
    assert not op.uses_template[other] and op.vptr[other] >= 0
    after = op.row(other)[1]
    assert after[0] != before[0] and np.array_equal(after[1:], before[1:])
    assert op.weights().tobytes() == reference.weights().tobytes()
    f = pos[:, 0] * pos[:, 1] + 0.5 * pos[:, 2] ** 2
    assert (op.apply(f, np.zeros(len(f))).tobytes()
            == reference.apply(f, np.zeros(len(f))).tobytes())

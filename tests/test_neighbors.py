"""The neighbour search (over each lattice node's lattice neighbours) against a k-d
tree, on regular and jittered lattices, including pairs exactly at the radius."""

import numpy as np
import pytest
from pairs import reference_pairs

from psph.numerics.lattice import Lattice
from psph.numerics.neighbours import build_neighbor_list


def check(lattice, n_rows, radius):
    pos, gid, _ = lattice.generate()  # gid is the index of generate()
    nl = build_neighbor_list(pos, n_rows, radius, gid, lattice)
    ref = reference_pairs(pos, range(n_rows), radius)
    for i in range(n_rows):
        row = nl.row(i)
        assert np.all(np.diff(row) > 0), "columns sorted by global id (here the index)"
        assert list(row) == ref[i]
    return nl


@pytest.mark.parametrize("jitter, h_over_dx", [(0.0, 1.0), (0.0, 1.25), (0.0, 1.5),
                                               (0.25, 1.5), (0.1, 1.25)])
def test_regular_and_jittered_lattices(jitter, h_over_dx):
    """Rows a part of the particles (as on a rank), columns over all; also at the
    support radius (h = dx: the pairs at exactly 2 dx are left out)."""
    lattice = Lattice((0.0, 0.0, 0.0), (1.0, 1.2, 0.8), 0.1, jitter=jitter, seed=5)
    nl = check(lattice, lattice.size * 2 // 3, 2.0 * h_over_dx * 0.1)
    assert nl.nnz > 10 * nl.n_rows


def test_pairs_exactly_at_the_radius_are_excluded():
    # dx = 0.25 and radius 0.75 are exact in binary, so lattice pairs at distance
    # 3 dx = 0.75 (e.g. (3,0,0) and (2,2,1)) sit exactly on the radius.
    lattice = Lattice((0, 0, 0), (2, 2, 2), 0.25)
    pos, _, _ = lattice.generate()
    nl = check(lattice, len(pos), 0.75)
    centre = int(np.argmin(np.linalg.norm(pos - 1.0, axis=1)))
    d = np.linalg.norm(pos[nl.row(centre)] - pos[centre], axis=1) / 0.25
    assert d.max() < 3.0
    # 122 lattice points have |n| <= 3 besides the centre; 30 of them lie at exactly 3
    assert len(d) == 122 - 30


def test_gid_fixes_the_column_order():
    lattice = Lattice((0, 0, 0), (0.5, 0.5, 0.5), 0.1)
    pos, gid, _ = lattice.generate()
    perm = np.random.default_rng(0).permutation(len(pos))
    nl = build_neighbor_list(pos[perm], len(pos), 0.25, gid[perm], lattice)
    for i in range(len(pos)):
        assert np.all(np.diff(gid[perm][nl.row(i)]) > 0)


def test_pairs_at_the_support_radius_do_not_depend_on_the_slab():
    """A lattice pair at exactly r = 3 dx = 2h sits on the cut-off; rounding decides
    whether r < 2h, but it must decide the same way whatever slab of the lattice a rank
    holds (a cell-linked search once missed such pairs for some cell origins)."""
    from psph.numerics.lattice import Lattice

    lattice = Lattice((0.0, 0.0, 0.0), (100e-6, 200e-6, 150e-6), 5e-6)
    positions, gid, _ = lattice.generate()
    radius = 2 * 1.5 * 5e-6
    full = build_neighbor_list(positions, len(positions), radius, gid, lattice)
    for first_plane in (3, 10, 17):
        keep = lattice.indices(gid)[:, 1] >= first_plane
        sub = build_neighbor_list(positions[keep], int(keep.sum()), radius, gid[keep], lattice)
        # rows whose support stays above the cut have the same neighbours (and the
        # columns are sorted by gid, so equal counts and equal gid sums mean equal sets)
        inner = lattice.indices(gid[keep])[:, 1] >= first_plane + 3
        count_sub = np.diff(sub.ptr)[inner]
        count_full = np.diff(full.ptr)[keep][inner]
        np.testing.assert_array_equal(count_sub, count_full)
        sums_sub = np.add.reduceat(gid[keep][sub.col], sub.ptr[:-1])[inner]
        sums_full = np.add.reduceat(gid[full.col], full.ptr[:-1])[keep][inner]
        np.testing.assert_array_equal(sums_sub, sums_full)


def test_every_bulk_row_of_a_lattice_has_the_same_neighbours():
    """Lattice pairs at r = 2h come out of the coordinate arithmetic a few ulps either
    side of the radius, depending on where they lie; they are left out everywhere, so
    every bulk row has the 92 lattice offsets with |o| < 3 and the same pattern (once
    22,051 of the 202,581 rows of this lattice had 107 neighbours, and only 1,207 had 92)."""
    lattice = Lattice((0.0, 0.0, 0.0), (100e-6, 200e-6, 150e-6), 2.5e-6)
    positions, gid, _ = lattice.generate()
    nl = build_neighbor_list(positions, len(positions), 3 * 2.5e-6, gid, lattice)
    ijk = lattice.indices(gid)
    bulk = np.flatnonzero(np.all((ijk >= 3) & (ijk < np.array(lattice.counts) - 3), axis=1))
    counts = np.diff(nl.ptr)[bulk]
    assert counts.min() == counts.max() == 92
    for i in bulk[:: len(bulk) // 50]:
        np.testing.assert_array_equal(gid[nl.row(i)] - gid[i], gid[nl.row(bulk[0])] - gid[bulk[0]])

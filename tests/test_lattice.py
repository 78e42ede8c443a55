"""Node-centred lattices: counts, divisibility, jitter, global ids."""

import numpy as np
import pytest

from psph.numerics.lattice import Lattice


def test_counts_are_length_over_dx_plus_one():
    lat = Lattice((0, 0, 0), (100e-6, 200e-6, 150e-6), 2.5e-6)
    assert lat.counts == (41, 81, 61)
    assert lat.size == 202_581
    pos, gid, _ = lat.generate()
    assert pos.shape == (202_581, 3)
    assert np.array_equal(gid, np.arange(lat.size))
    assert pos.min(axis=0) == pytest.approx((0, 0, 0))
    assert pos.max(axis=0) == pytest.approx((100e-6, 200e-6, 150e-6))


def test_dx_that_does_not_divide_the_box_is_an_error():
    with pytest.raises(ValueError, match=r"dx = 0\.3 does not divide the box side x"):
        Lattice((-5, -5, -5), (5, 5, 5), 0.3)
    with pytest.raises(ValueError, match="dx must be positive"):
        Lattice((0, 0, 0), (1, 1, 1), 0.0)


def test_jitter_moves_only_inner_particles_within_a_quarter_dx():
    reg = Lattice((-1, -1, -1), (1, 1, 1), 0.1)
    jit = Lattice((-1, -1, -1), (1, 1, 1), 0.1, jitter=0.25, seed=7)
    p0, g0, face = reg.generate()
    p1, g1, _ = jit.generate()
    offset = p1 - p0
    assert np.array_equal(g0, g1)
    assert np.all(offset[face] == 0.0)
    inner = offset[~face]
    assert np.abs(inner).max() <= 0.25 * 0.1
    assert np.abs(inner).max() > 0.24 * 0.1  # it does use the whole range
    assert abs(inner.mean()) < 2e-3 * 0.1  # uniform, centred
    # a different seed gives different offsets; the same seed the same ones
    p2, _, _ = Lattice((-1, -1, -1), (1, 1, 1), 0.1, jitter=0.25, seed=8).generate()
    assert not np.allclose(p1, p2)
    assert np.array_equal(p1, Lattice((-1, -1, -1), (1, 1, 1), 0.1, jitter=0.25, seed=7).generate()[0])


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_plane_ranges_reproduce_the_whole_lattice(axis):
    """Any split into plane ranges gives the same particles (what ranks rely on)."""
    lat = Lattice((0, 0, 0), (1.0, 0.8, 0.6), 0.1, jitter=0.25)
    pos, gid, face = lat.generate()
    parts = [lat.generate(axis, k, k + 3) for k in range(0, lat.counts[axis], 3)]
    gid_parts = np.concatenate([p[1] for p in parts])
    order = np.argsort(gid_parts)
    assert np.array_equal(gid_parts[order], gid)
    assert np.array_equal(np.concatenate([p[0] for p in parts])[order], pos)
    assert np.array_equal(np.concatenate([p[2] for p in parts])[order], face)

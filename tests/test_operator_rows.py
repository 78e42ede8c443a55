"""The operator's machinery for the laser case: row rebuild, mirror walls, the PSE blend.

Given a lattice in a box, when rows are rebuilt after removals, mirror images are used,
or a scheme with growing lattice modes is stabilised, then the weights equal a fresh
assembly, quadratic fields are reproduced at the faces, and no mode grows.
"""

import numpy as np
import pytest

from psph.numerics.lattice import Lattice
from psph.numerics.neighbours import build_neighbor_list
from psph.numerics.operator import assemble_operator
from psph.numerics.schemes.stability import interior_symbol, pse_blend

DX = 1.0


def box(n=(9, 9, 9), h_over_dx=1.5):
    lattice = Lattice((0.0, 0.0, 0.0), tuple(float(k - 1) for k in n), DX)
    pos, gid, _ = lattice.generate()
    nl = build_neighbor_list(pos, len(pos), 2 * h_over_dx * DX, gid, lattice)
    return lattice, pos, gid, nl, lattice.cell_volumes(gid)


@pytest.mark.parametrize("scheme", ["BSH", "PSE", "RKPM", "CSPM", "FMFS"])
def test_rebuilt_rows_equal_a_fresh_assembly_over_the_live_particles(scheme):
    lattice, pos, gid, nl, vol = box()
    mirror = (lattice.lo, lattice.hi)
    op = assemble_operator(pos, vol, nl, scheme, "wendland_quintic", 1.5, DX, mirror=mirror)
    rng = np.random.default_rng(3)
    dead = rng.random(len(pos)) < 0.1
    alive = ~dead
    op.rebuild_rows(np.arange(len(pos)), pos, vol, alive, np.zeros(len(pos), dtype=np.bool_))
    # a fresh assembly over the live particles only
    keep = np.flatnonzero(alive)
    nl2 = build_neighbor_list(pos[keep], len(keep), 3.0, gid[keep], lattice)
    fresh = assemble_operator(pos[keep], vol[keep], nl2, scheme, "wendland_quintic", 1.5, DX,
                              mirror=mirror)
    for new, old in enumerate(keep):
        c, w = op.row(old)
        c2, w2 = fresh.row(new)
        np.testing.assert_array_equal(gid[c], gid[keep][c2])
        np.testing.assert_allclose(w, w2, rtol=1e-12, atol=1e-12 * np.abs(w2).max())
    for i in np.flatnonzero(dead):
        assert op.row(i)[0].size == 0
    assert op.stability_bound() == pytest.approx(fresh.stability_bound(), rel=1e-12)


@pytest.mark.parametrize("scheme", ["PSE", "CSPM", "ICSPM", "FMFS"])
def test_mirror_walls_reproduce_an_even_quadratic_up_to_the_face(scheme):
    """``(x - lo)^2`` has zero slope at the face ``x = lo``: its mirror extension is the
    same quadratic, so every row near that face (the face row included) gets 2."""
    lattice, pos, gid, nl, vol = box(n=(9, 11, 13))
    op = assemble_operator(pos, vol, nl, scheme, "wendland_quintic", 1.5, DX,
                           mirror=(lattice.lo, lattice.hi))
    f = pos[:, 0] ** 2
    lap = op.apply(f, np.zeros(len(pos)))
    near_lo = pos[:, 0] < 3.0
    hi = np.array(lattice.hi)
    far_from_others = np.all((pos[:, 1:] > 3.0) & (pos[:, 1:] < hi[1:] - 3.0), axis=1)
    far_from_others &= pos[:, 0] < hi[0] - 3.0
    rows = near_lo & far_from_others
    assert rows.sum() == 3 * 3 * 5  # x in {0, 1, 2}, three y, five z
    np.testing.assert_allclose(lap[rows], 2.0, rtol=1e-9)


def test_mirror_pse_and_bsh_conserve_energy_with_cell_volumes():
    lattice, pos, gid, nl, vol = box(n=(7, 8, 9))
    f = np.random.default_rng(1).random(len(pos))
    for scheme in ("PSE", "BSH"):
        op = assemble_operator(pos, vol, nl, scheme, "cubic_spline", 1.5, DX,
                               mirror=(lattice.lo, lattice.hi))
        lap = op.apply(f, np.zeros(len(pos)))
        assert abs(np.dot(vol, lap)) < 1e-13 * np.dot(vol, np.abs(lap))


@pytest.mark.parametrize("scheme", ["FMFS", "CSPM", "RKPM"])
def test_thin_boxes_and_corrected_face_rows_assemble(scheme):
    """Boxes thinner than the support (a particle near both faces of an axis, up to 26
    images per point) and corrected schemes on face rows (a face particle is its own
    image at distance 0) assemble finite weights that annihilate constants."""
    for n in ((3, 3, 3), (2, 2, 12), (3, 3, 9)):
        lattice, pos, gid, nl, vol = box(n=n, h_over_dx=1.5)
        op = assemble_operator(pos, vol, nl, scheme, "wendland_quintic", 1.5, DX,
                               mirror=(lattice.lo, lattice.hi))
        assert np.all(np.isfinite(op.val))
        lap = op.apply(np.full(len(pos), 7.0), np.zeros(len(pos)))
        np.testing.assert_allclose(lap, 0.0, atol=1e-12)


@pytest.mark.parametrize("scheme, kernel, h, theta", [
    ("CSPM", "cubic_spline", 1.25, 0.036), ("CSPM", "cubic_spline", 1.5, 0.130),
    ("ICSPM", "cubic_spline", 1.5, 0.130), ("RKPM", "cubic_spline", 1.5, 0.061),
    ("FMFS", "cubic_spline", 1.5, 0.0), ("CSPM", "wendland_quintic", 1.5, 0.0),
    ("RKPM", "wendland_quintic", 1.0, 0.0),
])
def test_pse_blend_removes_exactly_the_growing_lattice_modes(scheme, kernel, h, theta):
    raw = interior_symbol(scheme, kernel, h)
    blend = pse_blend(scheme, kernel, h)
    assert blend == pytest.approx(theta, abs=1e-3)
    assert (raw.max() > 0) == (theta > 0)  # growing modes exactly where a blend is needed
    pse = interior_symbol("PSE", kernel, h)
    blended = (1 - blend) * raw + blend * pse
    assert blended.max() <= 1e-12  # no mode grows after the blend

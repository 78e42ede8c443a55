"""Images that carry the beam's flux across the mirrored top face (psph.numerics.face_images).

Given a lattice box with mirror walls, when the rows near the top face see images that
carry ``T_j + 2 d_j q / k``, then a field quadratic in depth with the boundary gradient
``-q/k`` gets the exact Laplacian up to the face for every scheme that is exact for
quadratics there, the shares of each face particle's power sum to one (the ledger closes),
and the flat plate and the Gaussian spot reach second order.
"""

import numpy as np
import pytest

from psph.numerics import face_images
from psph.numerics.lattice import Lattice
from psph.numerics.neighbours import build_neighbor_list
from psph.numerics.operator import assemble_operator

DX = 1.0


class NoHalo:
    """One rank: no ghosts to accumulate into or update."""

    def accumulate(self, values):
        pass

    def update(self, values):
        pass


def box(scheme, n=(9, 11, 10), surface=False):
    lattice = Lattice((0.0, 0.0, 0.0), tuple(float(k - 1) for k in n), DX)
    pos, gid, _ = lattice.generate()
    nl = build_neighbor_list(pos, len(pos), 3.0 * DX, gid, lattice)
    vol = lattice.cell_volumes(gid)
    rows = np.full(len(pos), surface)
    op = assemble_operator(pos, vol, nl, scheme, "wendland_quintic", 1.5, DX,
                           mirror=(lattice.lo, lattice.hi), surface_rows=rows,
                           surface_scheme=scheme)
    on_top = np.abs(pos[:, 2] - lattice.hi[2]) < 1e-12
    area = np.where(on_top, vol / (0.5 * DX), 0.0)  # the face particle's share of the face
    spread = face_images.build(pos, vol, len(pos), op, NoHalo(), lattice.lo, lattice.hi, area)
    return lattice, pos, vol, op, spread


@pytest.mark.parametrize("scheme", ["PSE", "CSPM", "ICSPM", "FMFS"])
def test_images_carry_the_boundary_gradient_of_a_quadratic(scheme):
    """``T = 1 - s d + c d^2`` (``d`` the depth) has ``k dT/dz = k s`` at the top: with the
    images' term ``sum_c g_ic s`` every row near the top gets ``2 c``, as in the bulk.
    (These schemes reproduce quadratics on the mirrored lattice to round-off; measured
    error 4e-13 at most, of a Laplacian of 2 c = 0.2.)"""
    lattice, pos, vol, op, spread = box(scheme)
    s, c = 0.7, 0.1
    d = lattice.hi[2] - pos[:, 2]
    lap = op.apply(1.0 - s * d + c * d * d, np.zeros(len(pos)))
    lap += np.bincount(spread.rows, weights=spread.gain * s, minlength=len(pos))
    near = d < 4.0
    assert np.abs(lap[near] - 2 * c).max() < 1e-11
    # without the images' term the top rows are far off: the test can fail
    plain = op.apply(1.0 - s * d + c * d * d, np.zeros(len(pos)))
    assert np.abs(plain[d < 0.5] - 2 * c).max() > 0.5


# how far the images' own power is from q A before the normalisation, measured: 1e-15 for
# the schemes exact for quadratics (their images carry the exact flux), 6.2e-4 for BSH,
# 0.106 for RKPM (exact for linear fields only); the bounds are a few times that
SCALE = {"BSH": 2e-3, "PSE": 1e-13, "RKPM": 0.15, "CSPM": 1e-13, "ICSPM": 1e-13,
         "FMFS": 1e-13}


@pytest.mark.parametrize("scheme", sorted(SCALE))
def test_each_face_particle_gives_exactly_its_power(scheme):
    """The shares of every face particle sum to one to round-off (the ledger's
    requirement), and the images' own total is ``q A`` to the scheme's consistency (the
    normalisation corrects what the scheme misses, it is not the model)."""
    lattice, pos, vol, op, spread = box(scheme)
    on_top = np.flatnonzero(spread.face)
    total = np.bincount(spread.cols, weights=spread.share, minlength=len(pos))
    assert np.abs(total[on_top] - 1.0).max() < 1e-14
    assert on_top.size == 9 * 11
    assert np.abs(spread.scale[on_top] - 1.0).max() < SCALE[scheme]
    # a face particle whose neighbour is removed spreads no longer
    alive = np.ones(len(pos), dtype=bool)
    alive[on_top[40] - 1] = False
    intact = spread.intact(alive)
    assert not intact[on_top[40]] and intact[on_top[0]]


@pytest.mark.parametrize("scheme", ["PSE", "RKPM", "CSPM", "FMFS"])
@pytest.mark.parametrize("side", [1, -1])
def test_odd_images_make_a_held_face_exact_for_a_linear_profile(scheme, side):
    """Held at ``T_w`` on the face, ``T = T_w + a d`` (``d`` the depth) is odd about it: with
    the odd images' term ``2 sum_j' w_ij' (T_w - T_j)`` over the even images the operator
    folds in, every row near the face gets 0, as a linear field should (these schemes are
    exact for linear fields; 1e-12 measured at most, of terms of order 1)."""
    lattice, pos, vol, op, _ = box(scheme)
    t_w, a = 2.0, 0.3
    face = lattice.hi[2] if side > 0 else lattice.lo[2]
    d = side * (face - pos[:, 2])
    field = t_w + a * d
    i, j, w, depth, on_face = face_images.explicit_images(pos, vol, len(pos), op, lattice.lo,
                                                         lattice.hi, axis=2, side=side)
    np.testing.assert_allclose(depth, d, atol=1e-12)
    lap = op.apply(field, np.zeros(len(pos)))
    even = lap.copy()
    lap += np.bincount(i, weights=2.0 * w * (t_w - field[j]), minlength=len(pos))
    near = (d < 4.0) & ~on_face
    assert np.abs(lap[near]).max() < 1e-10
    # the even images alone see an insulated face: 0.042 (FMFS) to 0.065 (PSE) measured
    assert np.abs(even[near]).max() > 0.02


@pytest.mark.parametrize("scheme,kernel", [("CSPM", "cubic_spline"), ("FMFS", "wendland_quintic")])
def test_odd_images_at_a_held_face_grow_no_mode(scheme, kernel):
    """Every eigenvalue of the free rows' operator with the held face's odd images has a
    negative real part (the held face is a Dirichlet boundary): -1.75e-2 and -6.7e-3 of
    the spectral radius measured at h = 1.5 dx (the hardest and the shipped interior
    scheme; studies/held_spectra.py runs all 24), as with even images."""
    from psph.studies.spectra import held_operators, rightmost_dense

    even, odd = held_operators(scheme, kernel, 1.5)
    assert rightmost_dense(odd) < -1e-3
    assert rightmost_dense(even) < -1e-3


def test_a_sphere_held_at_its_radius_holds_no_particle_and_images_every_row_near_it():
    """``held_at = "geometry"``: no particle is held; the rows near the surface (one-sided,
    so nothing folded) see the odd images, and the field ``T_w`` everywhere is steady (its
    images carry ``2 T_w - T_w``: no power, to round-off)."""
    from psph.studies import curved
    from psph.studies.verification import simulation

    cfg = curved.sphere_config(5e-6)
    from psph.parallel import world

    case, sim = simulation(cfg, world().split(world().rank))
    fixed = sim.effect("fixed_temperature")
    images = fixed.images
    assert images is not None and not images.folded and fixed.rows.size == 0
    # one-sided rows are not folded: the images fill every row near the surface
    assert np.unique(images.rows).size > 100
    t_w = cfg.effects.fixed_temperature.surface
    sim.context.conducted = np.full(sim.particles.n_local, t_w)
    out = np.zeros(sim.particles.n_owned)
    assert abs(images.add_rate(None, 0.0, out)) < 1e-12 * np.abs(images.weights).sum()
    assert np.abs(out).max() < 1e-9 * t_w * np.abs(images.weights).max()

"""The flux of a cut face spread over the rows under it (psph.numerics.surface_spread,
``numerics.cut_flux = "spread"``).

Given the flat plate with its top layers carved away at set-up by the removal rule, when
the beam meets the exposed particles, then their normals are the cut's (a cut that
reaches a mirrored wall continues beyond it), each absorber's shares sum to one (the
ledger closes), the shares' reference equals the face's area where the scheme is exact
for linear fields, and the cut face's temperature follows the erfc solution at second
order (``psph verify``'s ``flat_plate_cut_erfc``).
"""

import numpy as np
import pytest

from pathlib import Path

from psph.parallel.comm import world
from psph.studies import verification as v

SELF = world().split(world().rank)
ROOT = Path(__file__).resolve().parents[1]


def exposed(dx=5e-6, *overrides):
    cfg, case, sim, top = v.cut_plate(SELF, dx, 4, *overrides)
    laser = sim.effects[0]
    return sim, laser, laser.index


def test_cut_face_normals_at_the_mirrored_walls_are_the_cuts():
    """Every absorber of the cut (5 x 5 columns, each within a support of a side wall)
    has the normal (0, 0, 1) to round-off: a node beyond a mirrored wall counts as the
    node it mirrors. Counting none there tilts the normals by up to 0.3 (the test can
    fail)."""
    sim, laser, rows = exposed()
    assert rows.size == 25
    normal = laser.normals(rows)[:, :3]
    assert np.abs(normal - [0.0, 0.0, 1.0]).max() < 1e-12
    laser.void.mirrored = False
    tilted = laser.normals(rows)[:, :3]
    assert np.abs(tilted[:, :2]).max() > 0.1


@pytest.mark.parametrize("scheme", ["PSE", "CSPM", "FMFS"])
def test_each_cut_absorber_gives_exactly_its_power(scheme):
    """The shares of every absorber sum to one to round-off, every absorber spreads, and
    the rows take exactly the beam's power, whatever the scheme."""
    sim, laser, rows = exposed(5e-6, f"numerics.scheme={scheme}",
                               f"numerics.surface_scheme={scheme}")
    spread = laser.cut_shares
    n = sim.particles.n_owned
    assert np.all(spread.spread[rows])
    # the shares by absorber, in the shared list (one rank: its absorbers by global id)
    total = np.bincount(spread.cols, weights=spread.share, minlength=rows.size)
    assert total.size == rows.size and np.abs(total - 1.0).max() < 1e-14
    power = 1.0 + np.arange(rows.size)  # W, any powers
    taken = spread.deposit(SELF, power)
    assert abs(taken.sum() - power.sum()) <= 1e-14 * power.sum()


def test_the_shares_reference_is_the_area_where_the_scheme_is_conservative():
    """``sum V_i (L phi)_i^+`` is each absorber's area to round-off with PSE in every row
    (conservative and exact for linear fields: measured 5e-15 at most), so the normalisation
    changes nothing there. CSPM, not conservative, misses it by 9.5% (the test can fail:
    the normalisation then corrects the scheme, and the case is not second order)."""
    sim, laser, rows = exposed()
    assert np.abs(laser.cut_shares.scale[rows] - 1.0).max() < 1e-13
    # the power reaches the layers under the cut too, not the absorbers alone (two layers
    # at h = 1.5 dx, where PSE's (L phi)_i is positive)
    spread = laser.cut_shares
    below = np.unique(spread.rows[spread.share > 0.0])
    assert below.size == 2 * rows.size
    _, laser, rows = exposed(5e-6, "numerics.scheme=CSPM", "numerics.surface_scheme=CSPM")
    assert np.abs(laser.cut_shares.scale[rows] - 1.0).min() > 0.05


def test_cut_plate_closes_its_ledger_and_is_near_the_closed_form():
    """At dx = 5 um the cut face's temperature is 1.51e-2 of the rise short of the erfc
    solution (the verify case's coarsest row; 4.5e-2 is its tolerance, the particle
    deposit's 7.8e-2 misses it) and the ledger closes to round-off."""
    r = v.flat_plate_cut(SELF, 5e-6)
    assert r["surface"] < 2e-2
    assert r["residual"] < 1e-13
    assert abs(r["scale_min"] - 1.0) < 1e-13 and abs(r["scale_max"] - 1.0) < 1e-13


def test_a_mesh_refuses_the_cut_spread():
    """A mesh gives no exact depth below its surface: the key is refused, naming the legal
    value (a part of primitives takes it)."""
    import psph

    blade = ROOT / "examples" / "parts" / "drill_blade.toml"
    with pytest.raises(ValueError, match="numerics.cut_flux = 'spread'.*'particle'"):
        psph.load(str(blade), ["numerics.cut_flux=spread"])


@pytest.mark.parametrize("shape, point, depth", [
    ("sphere", (0.0, 0.0, 0.5), 0.5), ("sphere", (0.0, 0.0, 1.5), -0.5),
    ("cylinder", (0.0, 0.3, 0.0), 0.7), ("cylinder", (0.9, 0.0, 0.0), 0.1),
    ("box", (0.2, 0.5, 0.5), 0.2)])
def test_a_primitive_gives_its_exact_depth(shape, point, depth):
    """The distance inside the surface (negative outside), exact where one face is
    nearest: the sphere's and the cylinder's mantle (axis x, height 2: the caps 1 away)."""
    from psph.geometry.primitives import Part

    part = {"sphere": Part("sphere", centre=(0.0, 0.0, 0.0), radius=1.0),
            "cylinder": Part("cylinder", centre=(0.0, 0.0, 0.0), radius=1.0, height=2.0,
                             axis="x"),
            "box": Part("box", lo=(0.0, 0.0, 0.0), hi=(1.0, 1.0, 1.0))}[shape]
    assert part.depth(np.array([point]))[0] == pytest.approx(depth, abs=1e-15)


def test_a_fold_of_primitives_gives_the_depth_of_its_surface():
    """A box with a spherical pocket: the depth is the box's far from the pocket and the
    distance to the pocket's wall next to it."""
    from psph.geometry.primitives import Part
    from psph.geometry.solid import Solid

    solid = Solid.from_parts((Part("box", lo=(0.0, 0.0, 0.0), hi=(4.0, 4.0, 4.0)),
                              Part("sphere", operation="difference", centre=(2.0, 2.0, 4.0),
                                   radius=1.0)))
    d = solid.depth(np.array([[0.5, 2.0, 2.0], [2.0, 2.0, 2.5], [2.0, 2.0, 3.5]]))
    assert d == pytest.approx([0.5, 0.5, -0.5], abs=1e-15)


def test_a_sphere_under_the_beam_follows_the_legendre_series():
    """At dx = 5 um the cap's absorbers are within 5.25e-2 of the pole's rise of the series
    (verify's coarsest row; the column's top particle taking its power is 0.50 off: the
    test can fail), the pool of shares delivers the beam's power, and the ledger closes to
    round-off."""
    from psph.studies import curved

    r = curved.sphere_beam(SELF, 5e-6)
    assert r["error"] < 0.08
    assert r["power_error"] < 2e-5  # the shadow's area, 7.7e-6 measured
    assert r["residual"] < 1e-13


def test_the_legendre_series_keeps_the_mean_rise():
    """The series' volume mean is ``3 I t / (4 rho c R)`` (its n = 0 term): 2.1e-7 measured
    with 60 x 60 Gauss points, their error."""
    from psph.studies import curved

    m = v.config("laser_27k").material
    R, intensity, t = 40e-6, 1e9, 18e-6
    nodes, w = np.polynomial.legendre.leggauss(60)
    x = 0.5 * (nodes + 1.0)
    X, MU = np.meshgrid(x, nodes, indexing="ij")
    rise = curved.sphere_beam_rise(X * R, MU, t, R, intensity, m)
    mean = 1.5 * np.sum(0.5 * w[:, None] * w[None, :] * X**2 * rise)
    exact = 3.0 * intensity * t / (4.0 * m.density * m.heat_capacity * R)
    assert abs(mean / exact - 1.0) < 1e-6

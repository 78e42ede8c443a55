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


def test_an_absorbers_power_lands_under_it():
    """A unit power on one absorber reaches only rows within a support (2h) of it: the
    shared list's order maps every absorber's power to its own rows (a wrong permutation
    sent it 25 dx away)."""
    sim, laser, rows = exposed()
    spread = laser.cut_shares
    p = sim.particles.positions
    support = 2.0 * sim.operator.h
    for k in (0, 7, 12, 24):
        power = np.zeros(rows.size)
        power[k] = 1.0
        taken = spread.deposit(SELF, power)
        assert taken.sum() == pytest.approx(1.0, abs=1e-14)
        reach = np.linalg.norm(p[np.flatnonzero(taken)] - p[rows[k]], axis=1)
        assert reach.max() < support


def test_a_pocket_in_the_face_deposits_the_beams_power():
    """The top face's images and the cut's spread together: a pocket of 2 x 2 columns, 2
    layers deep, in the middle of the plate; the rows take exactly the absorbers' power."""
    cfg, case, sim, top = v.cut_plate(SELF, 2.5e-6, 0)
    p = sim.particles.positions
    middle = (np.abs(p[:, 0] - 10e-6) < 2.6e-6) & (np.abs(p[:, 1] - 10e-6) < 2.6e-6)
    v.carve(case, sim, middle & (p[:, 2] > cfg.domain.lz - 1.6 * 2.5e-6))
    laser = sim.effects[0]
    laser.refresh()
    rows = laser.index
    factor = laser.normal_z if laser.params.normal_factor == "nz" else 1.0
    incident = float(np.sum(factor * laser.column_intensity[rows] * laser.column_area[rows]))
    assert sim.context.face_spread is not None and laser.cut_shares.spread[rows].any()
    assert laser.power == pytest.approx(incident, rel=1e-13)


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
    """The distance inside the nearest face: the sphere's, the cylinder's mantle (axis x,
    height 2: the caps 1 away) and the box's; negative outside the sphere."""
    from psph.geometry.primitives import Part

    part = {"sphere": Part("sphere", centre=(0.0, 0.0, 0.0), radius=1.0),
            "cylinder": Part("cylinder", centre=(0.0, 0.0, 0.0), radius=1.0, height=2.0,
                             axis="x"),
            "box": Part("box", lo=(0.0, 0.0, 0.0), hi=(1.0, 1.0, 1.0))}[shape]
    assert part.faces(np.array([point]))[0].min(axis=0)[0] == pytest.approx(depth, abs=1e-15)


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


def test_the_legendre_series_takes_the_beams_flux_at_the_surface():
    """``k dT/dr = I max(mu, 0)`` at ``r = R``, the boundary condition every harmonic and
    mode must meet: 4e-5 of ``I`` measured at 120 harmonics (the truncation, from the kink
    at the rim), by central differences of 1e-4 R."""
    from psph.studies import curved

    m = v.config("laser_27k").material
    R, intensity, t = 40e-6, 1e9, 18e-6
    mu = np.array([0.95, 0.7, 0.4, -0.5])
    d = 1e-4 * R
    slope = (curved.sphere_beam_rise(R + d, mu, t, R, intensity, m)
             - curved.sphere_beam_rise(R - d, mu, t, R, intensity, m)) / (2.0 * d)
    assert np.abs(m.conductivity * slope / intensity - np.maximum(mu, 0.0)).max() < 1.5e-4


def test_a_row_by_a_holes_rim_takes_the_lit_top_face():
    """A box with a vertical hole: a point 0.5 under the top face and 0.2 from the hole's
    wall takes the top face (depth 0.5, normal up), not the nearer wall the vertical beam
    does not reach; halfway down the wall, the top face still (the hole's bottom, lit
    too, lies below it)."""
    from psph.geometry.primitives import Part
    from psph.geometry.solid import Solid

    solid = Solid.from_parts((Part("box", lo=(0.0, 0.0, 0.0), hi=(4.0, 4.0, 4.0)),
                              Part("cylinder", operation="difference", centre=(2.0, 2.0, 3.0),
                                   radius=1.0, height=2.0)))
    depth, normal = solid.lit_foot(np.array([[3.2, 2.0, 3.5]]), (0.0, 0.0, 1.0))
    assert depth[0] == pytest.approx(0.5, abs=1e-12)
    assert np.abs(normal[0] - [0.0, 0.0, 1.0]).max() < 1e-12
    depth, normal = solid.lit_foot(np.array([[3.2, 2.0, 2.5]]), (0.0, 0.0, 1.0))
    assert depth[0] == pytest.approx(1.5, abs=1e-12)
    # the beam's source below: the nearest face that faces down, the box's bottom
    depth, normal = solid.lit_foot(np.array([[3.2, 2.0, 2.5]]), (0.0, 0.0, -1.0))
    assert depth[0] == pytest.approx(2.5, abs=1e-12) and normal[0, 2] == -1.0


def test_the_columns_by_a_holes_rim_keep_most_of_their_power():
    """The predrilled part with the spread: the columns within 6 um of the rim take 68 to
    106% of their power (the single tangent plane misses the corner's second face), those
    20 um and more away 98 to 102% (measured); the bounds allow a few points more."""
    from psph.studies import curved

    bands = curved.rim_shares(SELF)
    assert bands[0]["columns"] > 5 and 0.6 < bands[0]["min"] and bands[0]["max"] < 1.15
    assert 0.96 < bands[-1]["min"] and bands[-1]["max"] < 1.04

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

from psph.parallel.comm import world
from psph.studies import verification as v

SELF = world().split(world().rank)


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


def test_a_part_refuses_the_cut_spread():
    """A part's surface is its geometry, not the cells' ends: the key is refused, naming
    the legal value."""
    from dataclasses import replace

    from psph.studies import curved

    cfg, _ = curved.flux_config(5e-6, "sphere")
    with pytest.raises(ValueError, match="numerics.cut_flux = 'spread'.*'particle'"):
        replace(cfg, numerics=replace(cfg.numerics, cut_flux="spread"))

"""The removal's cascade down the beam columns (effects.removal.excess = "down").

Given a column whose top particle took several layers' worth of enthalpy in one step,
when removal passes each removed particle's excess to the particle below, then every
layer that the energy melts goes in the same step, the energy is exact, the last one
keeps the remainder, and each went at the time its energy arrived within the step.
"""

import numpy as np
import pytest

from psph.geometry.labels import INTERIOR, REMOVED
from psph.physics.effects.removal import _below, _pass_down


def column(n=6):
    ijk = np.zeros((n, 3), dtype=np.int32)
    ijk[:, 2] = np.arange(n)  # index i is layer i, the top last
    return ijk


def test_the_particle_below_is_found_in_the_column():
    ijk = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 1], [1, 0, 1], [0, 0, 2]], dtype=np.int32)
    assert list(_below(ijk, 5)) == [-1, -1, 0, 1, 2]


def test_a_top_with_two_and_a_half_layers_of_excess_melts_them_in_one_step():
    n, threshold, dt = 6, 10.0, 2.0
    below = _below(column(n), n)
    field = np.zeros(n)
    field[5] = threshold + 25.0  # 2.5 layers' worth above its own threshold
    previous = np.zeros(n)
    molten = np.zeros(n, dtype=np.uint8)
    molten[5] = 1
    label = np.full(n, INTERIOR)
    early = np.zeros(n)
    energy = field.sum()
    gone, layers = _pass_down(np.array([5]), below, label, molten, field, previous,
                              np.ones(n), threshold, dt, early)
    assert list(gone) == [3, 4, 5] and layers == 3
    np.testing.assert_array_equal(field, [0.0, 0.0, 5.0, 10.0, 10.0, 10.0])
    assert field.sum() == energy  # exact: whole numbers here
    # the top took 35 in the step: it passed the threshold 25/35 of dt before the end, the
    # next 15/35, the last 5/35 (the front's times within the step)
    np.testing.assert_allclose(early[[5, 4, 3]], np.array([25.0, 15.0, 5.0]) / 35.0 * dt,
                               rtol=1e-15)


def test_the_bottom_of_a_column_keeps_its_excess_and_a_removed_particle_stops_it():
    n, threshold = 3, 1.0
    below = _below(column(n), n)
    field = np.array([0.0, 0.0, 100.0])
    label = np.full(n, INTERIOR)
    molten = np.array([0, 0, 1], dtype=np.uint8)
    gone, _ = _pass_down(np.array([2]), below, label, molten, field, np.zeros(n), np.ones(n),
                         threshold, 1.0, np.zeros(n))
    assert list(gone) == [0, 1, 2] and field[0] == pytest.approx(98.0)  # taken out with it
    field = np.array([0.0, 0.0, 100.0])
    label[1] = REMOVED  # nothing live below: the particle takes its excess out
    gone, _ = _pass_down(np.array([2]), below, label, np.array([0, 0, 1], dtype=np.uint8),
                         field, np.zeros(n), np.ones(n), threshold, 1.0, np.zeros(n))
    assert list(gone) == [2] and field[2] == 100.0


@pytest.mark.parametrize("where", ["top", "bottom", "side"])
def test_a_particle_past_its_removal_enthalpy_is_removed_on_any_face(where):
    """Far past the threshold (a step of a 5000 W pulse leaves 1e5 K of state), on the top,
    the bottom or a side face: removed in that step, its excess down the column or out
    with it, the ledger closed to round-off, and no watchdog stop."""
    from psph.geometry import labels
    from psph.parallel import world
    from psph.studies.verification import config, only, simulation

    latent = ("material.solidus_temperature=1658", "material.liquidus_temperature=1723",
              "material.latent_heat_fusion=2.7e5", "effects.enthalpy.latent_heat=true")
    cfg = config("drilling", "domain.lx=40e-6", "domain.ly=40e-6", "domain.lz=40e-6",
                 *latent, "effects.removal.model=melt")
    cfg = only(cfg, enthalpy=True, removal=True)
    case, sim = simulation(cfg, world().split(world().rank))
    removal = sim.effect("removal")
    ijk = {"top": [4, 4, 8], "bottom": [4, 4, 0], "side": [0, 4, 4]}[where]
    i = int(np.flatnonzero((case.ijk == ijk).all(axis=1))[0])
    before = float(sim.field[i])
    sim.field[i] = removal.threshold + 1e5
    row = sim.step()
    assert case.label[i] == labels.REMOVED and row["n_removed"] >= 1
    # the energy put in by hand is the ledger's whole residual, to round-off (measured
    # 1e-15 relative): every joule of it is stored, or removed with what left
    injected = case.heat_capacity[i] * (removal.threshold + 1e5 - before)
    assert abs(row["residual"]) == pytest.approx(injected, rel=1e-12)


def test_the_watchdog_passes_over_what_leaves_but_not_a_non_finite_value():
    """A particle that this step's removal takes may be far out of bounds (its energy goes
    with it or down its column), but not infinite or NaN: that is still a blow-up."""
    from psph.stepping.watchdog import _scan

    field = np.array([300.0, 2e5, np.inf, np.nan, 400.0])
    label = np.full(5, INTERIOR)
    leaving = np.array([0, 1, 1, 0, 0], dtype=np.uint8)
    bad, hi, lo = _scan(field, label, leaving, 5, 0.0, 1e5)
    assert bad == 2 and hi == 2e5 and lo == 300.0
    leaving[2] = 0
    field[2] = 500.0
    assert _scan(field, label, leaving, 5, 0.0, 1e5)[0] == 3  # the NaN, not left

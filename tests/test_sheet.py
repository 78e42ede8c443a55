"""The sheet case: verification of the laser-drilling model against known answers.

Given small sheets built from the shipped scenes, when they run, then flux, losses,
energy, normals and the removal update match exact or hand-checked values.
"""

from dataclasses import replace

import numpy as np
import pytest

from psph.physics import effects
from psph.geometry import labels
from psph.physics.normals import LabelGrid
from psph.physics.absorbers import column_tops
from psph.cases import run as run_case
from psph.config.effects import Effects
from psph.errors import SetupError, WatchdogError
from psph.numerics.neighbours import PAIR_MARGIN
from psph.parallel import world
from psph.studies import verification
from psph.studies.verification import config, only, simulation

SELF = world().split(world().rank)  # each rank runs these serial tests on its own


# --- flat plate (docs/laser-verification.md) ---------------------------------------------
def test_flat_plate_matches_erfc_and_converges():
    coarse = verification.flat_plate(SELF, 5e-6)
    fine = verification.flat_plate(SELF, 2.5e-6)
    assert fine["l2"] < 0.6 * coarse["l2"] and fine["max"] < 0.7 * coarse["max"]
    assert fine["l2"] < 6e-3 and fine["max"] < 4e-2  # of the surface temperature rise
    # stored energy = q * area * t (no removal, no losses): measured 5.3e-15 and 3.4e-16,
    # the round-off of 400 steps of sums over 27k particles
    assert fine["energy_error"] < 2e-14 and fine["absorbed_error"] < 2e-15


def test_flat_plate_converges_faster_with_mirror_walls():
    mirror = verification.flat_plate(SELF, 2.5e-6)
    seed_like = verification.flat_plate(SELF, 2.5e-6, "numerics.walls=one_sided",
                                        "numerics.volumes=full")
    assert mirror["max"] < 0.2 * seed_like["max"]


# --- energy balance (docs/laser-model.md) -----------------------------------------
@pytest.mark.parametrize("scheme, integrator", [("BSH", "euler"), ("PSE", "euler"),
                                                ("PSE", "rk4")])
@pytest.mark.parametrize("all_effects", [False, True])
def test_energy_balance_is_exact_with_one_conservative_scheme(scheme, integrator, all_effects):
    cfg = config("laser_27k", f"numerics.scheme={scheme}", f"numerics.surface_scheme={scheme}",
                 f"numerics.integrator={integrator}")
    if not all_effects:
        cfg = only(cfg, laser=True)
    s = run_case(cfg, SELF)["summary"]
    e = s["energy"]
    assert e["relative_residual"] <= 3e-14  # measured 1.0e-15 to 7.8e-15: round-off
    if all_effects:
        assert e["lost"] > 0 and e["removed_energy"] > 0 and s["labels"]["removed"] > 0
    else:
        assert e["lost"] == 0 and e["removed_energy"] == 0
        assert e["stored"] == pytest.approx(e["absorbed"], rel=3e-14)


PAIRS = [("FMFS", "PSE"), ("FMFS", "BSH"), ("BSH", "PSE"), ("PSE", "BSH")]


@pytest.mark.parametrize("scheme, surface", PAIRS)
def test_pair_coupling_conserves_energy_with_removal(scheme, surface):
    cfg = config("laser_27k", "time.end=30e-6", "effects.laser.end=30e-6",
                 f"numerics.scheme={scheme}", f"numerics.surface_scheme={surface}")
    s = run_case(cfg, SELF)["summary"]
    assert s["coupling"] == "pairs"  # "auto" for these schemes
    assert s["labels"]["removed"] > 250  # the hole is open: rows were rebuilt and re-coupled
    # measured 4.9e-16 to 2.8e-15 (psph/numerics/coupling.py): round-off of 26 steps of sums over
    # 27k particles; the rows' own coupling leaks 1.4e-4 to 4.5e-4 here
    assert s["energy"]["relative_residual"] < 1e-14


@pytest.mark.parametrize("scheme", ["BSH", "PSE", "FMFS"])
def test_pair_coupling_conserves_energy_with_fmfs_surface_rows(scheme):
    # FMFS on the one-sided rows of an open hole grows (with either coupling), so this
    # pair is checked on the intact sheet
    cfg = config("laser_27k", "time.end=30e-6", "effects.laser.end=30e-6",
                 f"numerics.scheme={scheme}", "numerics.surface_scheme=FMFS")
    s = run_case(only(cfg, laser=True, convection=True, radiation=True), SELF)["summary"]
    assert s["energy"]["relative_residual"] < 1.5e-14  # measured 2.9e-15 to 3.8e-15


@pytest.mark.parametrize("scheme", ["RKPM", "CSPM", "ICSPM"])
def test_averaged_conductances_conserve_the_corrected_schemes_energy(scheme):
    s = run_case(config("laser_27k", "time.end=30e-6", "effects.laser.end=30e-6",
                        f"numerics.scheme={scheme}"), SELF)["summary"]
    assert s["coupling"] == "average"  # "auto": their cross pairs' PSE weights would grow
    assert s["labels"]["removed"] > 250  # the hole is open: rows were rebuilt and averaged
    # measured 8.6e-16 (CSPM, ICSPM) and 1.4e-15 (RKPM): round-off; each row its own
    # weights ("rows") leaks 5.3e-3 and 1.8e-2 here
    assert s["energy"]["relative_residual"] < 1e-14


@pytest.mark.parametrize("scheme", ["RKPM", "CSPM"])
def test_the_corrected_schemes_own_rows_leak_energy(scheme):
    s = run_case(config("laser_27k", "time.end=30e-6", "effects.laser.end=30e-6",
                        f"numerics.scheme={scheme}", "numerics.coupling=rows"), SELF)["summary"]
    # measured 5.3e-3 (CSPM) and 1.8e-2 (RKPM): reported, not round-off
    assert 2e-3 < s["energy"]["relative_residual"] < 4e-2


def test_row_coupling_of_mixed_schemes_leaks_energy():
    s = run_case(config("laser_27k", "time.end=30e-6", "effects.laser.end=30e-6",
                        "numerics.coupling=rows"), SELF)["summary"]
    assert (s["scheme"], s["surface_scheme"]) == ("FMFS", "PSE")
    # measured 4.5e-4: each row its own scheme, so the FMFS-PSE pairs do not cancel
    assert 1.5e-4 < s["energy"]["relative_residual"] < 1.5e-3


# --- absorbed power and losses --------------------------------------------------------
@pytest.mark.parametrize("profile, factor", [("as_printed", 0.5), ("normalised", 1.0)])
def test_absorbed_power_on_a_flat_top_face(profile, factor):
    r = verification.absorbed_power(SELF, 2.5e-6, profile=profile)
    assert r["error"] < 1e-5  # measured 3.5e-6: the Gaussian sampled at dx = 2.5 um
    # the face catches all but the tails of the beam beyond it (6.3e-5 of the power)
    assert r["exact"] == pytest.approx(factor * r["nominal"], rel=2e-4)
    assert r["absorbers"] == r["columns"]  # every top-face particle absorbs


@pytest.mark.parametrize("radius", [2e-6, 3e-6, 5e-6, 10e-6, 25e-6])
def test_every_beam_radius_deposits_the_beams_power_on_the_intact_face(radius):
    """The drilling scene's beam (a_L P_L = 40 W, integrated over each column) on its
    intact face at dx = 5 um: 40 W to 1e-13 where the face catches the whole beam (a
    few ulps of the column sum measured), and 39.9975 W at r_b = 25 um, where the
    Gaussian's tails beyond the face (erf) take 6.3e-5. Sampled at the columns' centres
    the 2 um beam deposited 159 W."""
    import math

    cfg = config("drilling", f"effects.laser.beam_radius={radius}")
    case, sim = simulation(cfg, SELF)
    laser = next(e for e in sim.effects if e.name == "laser")
    d = cfg.domain
    caught = (math.erf(math.sqrt(2) * d.lx / 2 / radius)
              * math.erf(math.sqrt(2) * d.ly / 2 / radius))
    assert case.beam["profile_W"] == pytest.approx(40.0, rel=1e-15)
    assert laser.power == pytest.approx(40.0 * caught, rel=1e-13)
    assert laser.power == pytest.approx(40.0, rel=1e-3)  # the bar: 40 W within 0.1%


def test_a_beam_narrower_than_two_dx_is_warned_of(capfd, caplog):
    case, sim = simulation(config("drilling", "effects.laser.beam_radius=3e-6"), SELF)
    err = capfd.readouterr().err + caplog.text  # psph's logger, or pytest's capture of it
    assert "effects.laser.beam_radius = 3e-06 m is under 2 dx" in err
    assert "it needs dx <= 1.5e-06 m" in err


def test_loss_from_a_uniformly_hot_box():
    # the face areas add up to the box's area exactly; measured 0, allow round-off
    assert verification.hot_box_loss(SELF)["error"] < 1e-15  # 1.4e-16: a few ulps of the sum


def test_a_hot_box_cools_as_the_lumped_solution():
    """The temperature history, not just the power: the mean (2.5e-5 of the 40 K drop
    measured) and the hottest and coldest particles (8.4e-4: the inner profile that
    conduction needs to carry the losses) against the lumped solution."""
    r = verification.hot_box_cooling(SELF)
    assert r["mean_error"] < 1e-4
    assert r["error"] < 2.5e-3


# --- normals --------------------------------------------------------------------------
@pytest.mark.parametrize("method", ["void", "labels"])
def test_normal_of_a_flat_top_face_is_vertical(method):
    nz = verification.flat_face_normals(SELF, 5e-6, method)
    assert nz.size > 100
    # the flat face's supports are symmetric: measured 0 (void) and 2.2e-16 (labels)
    np.testing.assert_allclose(nz, 1.0, atol=1e-12)


def test_normals_tilt_inside_a_cone_shaped_hole():
    r = verification.cone_normals(SELF, 45.0)
    assert r["count"] > 50
    # measured: the median n_z is sin(45 deg) to round-off (the lattice's diagonal
    # symmetry), the median radial component 0.011 off its exact value
    assert abs(np.median(r["n_z"]) - r["exact_n_z"]) < 1e-12
    assert abs(np.median(r["radial"]) - r["exact_radial"]) < 0.03


# --- removal and labels ---------------------------------------------------------------
@pytest.mark.parametrize("rule", ["nearest", "support"])
def test_one_particle_reaching_the_melting_point(rule):
    cfg = config("laser_27k", "domain.lx=40e-6", "domain.ly=40e-6", "domain.lz=40e-6",
                 "numerics.scheme=FMFS", "numerics.chi=0.01")
    cfg = only(cfg, removal=replace(cfg.effects.removal, candidates=rule))
    case, sim = simulation(cfg, SELF)
    before = case.label.copy()
    centre = int(np.flatnonzero((case.ijk == [4, 4, 4]).all(axis=1))[0])
    sim.field[centre] = 2.0 * cfg.material.melting_temperature
    row = sim.step()
    assert row["n_removed"] == 1 and case.label[centre] == labels.REMOVED
    offsets = np.abs(case.ijk - case.ijk[centre])
    if rule == "nearest":
        near = (offsets.max(axis=1) == 1)
    else:
        d = np.linalg.norm(sim.particles.positions - sim.particles.positions[centre], axis=1)
        near = (d < 2 * sim.operator.h * (1 - PAIR_MARGIN)) & (d > 0)
    changed = np.flatnonzero(case.label != before)
    expected = np.flatnonzero(near & (before == labels.INTERIOR))
    assert set(changed) == set(expected) | {centre}
    assert (case.label[expected] == labels.SURFACE).all()
    assert sim.effect("removal").removed_time[centre] == pytest.approx(sim.dt)
    # no row reads the removed particle any more ...
    assert not np.any(sim.operator.col[sim.operator.entries()[0]] == centre)
    # ... so poisoning it changes nothing
    sim.field[centre] = np.nan
    sim.step()
    live = case.label != labels.REMOVED
    assert np.isfinite(sim.field[live]).all()


# --- watchdog -------------------------------------------------------------------------
def test_watchdog_stops_an_unstable_run_and_keeps_its_output(tmp_path):
    cfg = config("laser_27k", "numerics.chi=2.0", "numerics.accept_unstable=true",
                 "numerics.scheme=PSE", f"output.dir={str(tmp_path)!r}")
    with pytest.raises(WatchdogError) as info:
        run_case(cfg, SELF)
    message = str(info.value)
    for word in ("step", "gid", "label", "conduction", "laser", "K/s"):
        assert word in message
    assert (tmp_path / "failure.json").exists() and (tmp_path / "fields_at_failure.npz").exists()
    lines = (tmp_path / "diagnostics.csv").read_text().splitlines()
    assert len(lines) >= 2
    assert not (tmp_path / "summary.json").exists()


def test_chi_above_the_stability_limit_is_refused():
    with pytest.raises(SetupError, match="numerics.chi = 2.0 is above the stability"):
        simulation(config("laser_27k", "numerics.chi=2.0"), SELF)


# --- only the effects a scene calls for -----------------------------------------------
def test_absent_effects_are_never_built():
    before = effects.BUILT.copy()
    cfg = only(config("laser_27k", "time.end=5e-6", "effects.laser.end=5e-6"), laser=True)
    s = run_case(cfg, SELF)["summary"]
    assert effects.BUILT["laser"] == before["laser"] + 1
    for name in ("convection", "radiation", "removal"):
        assert effects.BUILT[name] == before[name]
    assert s["effects"] == ["laser"]
    assert set(s["time"]["per_effect"]) == {"conduction", "laser"}


def test_effects_at_zero_strength_equal_absent_effects():
    base = config("laser_27k", "time.end=20e-6", "effects.laser.end=20e-6",
                  "numerics.scheme=PSE")
    c = base.effects
    zero = replace(base, effects=Effects(
        laser=c.laser, removal=c.removal,
        convection=replace(c.convection, coefficient=0.0),
        radiation=replace(c.radiation, emissivity=0.0)))
    absent = only(base, laser=True, removal=True)
    a = run_case(zero, SELF, keep_fields=True)
    b = run_case(absent, SELF, keep_fields=True)
    np.testing.assert_allclose(a["fields"]["temperature"], b["fields"]["temperature"],
                               rtol=1e-13, atol=0)
    np.testing.assert_array_equal(a["fields"]["label"], b["fields"]["label"])
    assert a["summary"]["effects"] == ["laser", "convection", "radiation", "removal"]
    assert b["summary"]["effects"] == ["laser", "removal"]
    # and a laser at zero power heats nothing
    dark = only(base, laser=replace(c.laser, power=0.0))
    f = run_case(dark, SELF, keep_fields=True)["fields"]
    assert np.all(f["temperature"] == base.material.initial_temperature)


def test_pulse_start_and_end():
    cfg = only(config("laser_27k", "time.end=20e-6", "numerics.scheme=PSE"),
               laser=replace(config().effects.laser, start=5e-6, end=10e-6))
    series = run_case(cfg, SELF)["series"]
    power = np.array([r["absorbed_power"] for r in series])
    t0 = np.array([r["time"] for r in series]) - series[0]["time"]  # step start times
    on = (t0 >= 5e-6 - 1e-12) & (t0 < 10e-6 - 1e-12)
    assert np.all(power[on] > 0) and np.all(power[~on] == 0)


def test_template_rows_change_the_speed_not_the_result():
    """The bulk rows' shared template moves weights by at most 1e-12 of their size: the
    whole laser run (removal included) keeps its labels and its temperatures to 1e-11."""
    with_template = run_case(config("laser_27k"), SELF, keep_fields=True)
    without = run_case(config("laser_27k", "numerics.template=false"), SELF, keep_fields=True)
    s = with_template["summary"]
    # measured 9154 of 26691 (34%): the rows within 2h of a face or the hole have cross
    # pairs (psph/numerics/coupling.py), the rest of the bulk shares the template
    assert s["template_rows"] > 0.3 * s["particles"] and without["summary"]["template_rows"] == 0
    assert s["labels"]["removed"] > 500
    a, b = with_template["fields"], without["fields"]
    np.testing.assert_array_equal(a["label"], b["label"])
    live = a["label"] != labels.REMOVED
    np.testing.assert_allclose(a["temperature"][live], b["temperature"][live], rtol=1e-11)


def test_the_validity_bar_can_fail():
    """The bar bounds the temperatures *before* removal (after it, nothing above T_m is
    left to see): a real 27k run passes with its pre-removal maximum above T_m, and the
    same summary with that maximum, or the minimum, moved past the bound fails."""
    from psph.studies.validity import violations

    cfg = config("laser_27k", "time.end=40e-6", "effects.laser.end=40e-6")
    s = run_case(cfg, SELF)["summary"]
    ex = s["extremes"]
    t_m = cfg.material.melting_temperature
    assert ex["max_temperature_before_removal"] > t_m >= ex["max_temperature"]
    assert violations(s, cfg) == []
    too_hot = {**s, "extremes": {**ex, "max_temperature_before_removal":
                                 t_m + ex["max_source_rise"] + 1.0}}
    too_cold = {**s, "extremes": {**ex, "min_temperature_before_removal": 298.0}}
    broken = {**s, "extremes": {**ex, "max_temperature_before_removal": float("nan")}}
    assert "before removal" in violations(too_hot, cfg)[0]
    assert "fell below 299" in violations(too_cold, cfg)[0]
    assert "not finite" in violations(broken, cfg)[0]


@pytest.mark.parametrize("absorbers", ["exposed", "all_surface"])
def test_the_absorbers_and_loss_lists_kept_from_the_changed_particles_are_the_full_ones(
        absorbers):
    """The laser's candidates (the column tops, or every surface particle), its label grid
    and the loss lists are kept from the particles whose labels changed in a step; over a
    drilling run (removal every few steps) they stay what a pass over every particle
    gives, and the absorbed power is the same as after a full refresh, to the bit."""
    cfg = config("laser_27k", "time.end=60e-6", f"effects.laser.absorbers={absorbers}")
    case, sim = simulation(cfg, SELF)
    laser = sim.effect("laser")
    losses = [sim.effect("convection"), sim.effect("radiation")]
    n = sim.particles.n_owned
    nx, ny, _ = case.lattice.counts
    removals = 0
    while sim.t < cfg.time.end * (1 - 1e-9):
        removals += sim.step()["n_removed"] > 0
        surface = np.flatnonzero(labels.is_surface(case.label[:n]))
        for loss in losses:
            assert np.array_equal(loss.index, surface)
            area, per_kelvin = loss._areas(surface)  # what a full refresh makes
            assert loss.area.tobytes() == area.tobytes()
            assert loss.per_kelvin.tobytes() == per_kelvin.tobytes()
        if absorbers == "exposed":
            tops = column_tops(case.ijk, case.label, n, nx, ny)
            assert np.array_equal(laser._tops.tops(), tops)
        else:
            assert np.array_equal(laser._surface.index, surface)
        grid = LabelGrid(laser.void.ijk).update(case.label)  # the void's labels
        assert np.array_equal(laser.void.grid.grid, grid)
    index, rate, power = laser.index.copy(), laser.rate.copy(), laser.power
    laser.refresh()  # everything from the labels
    assert np.array_equal(laser.index, index) and laser.rate.tobytes() == rate.tobytes()
    assert laser.power == power and removals > 10


def test_the_summary_records_a_uniform_beam_without_infinity(tmp_path):
    """A uniform flux carries no finite total: the beam's record in summary.json says
    None (null), not Infinity."""
    import json

    import psph

    psph.run(psph.load("flat_plate", ["time.end=2e-6", "effects.laser.end=2e-6"]),
             out=str(tmp_path))
    beam = json.loads((tmp_path / "summary.json").read_text())["beam"]
    assert beam["profile_W"] is None and beam["intact_face_W"] > 0

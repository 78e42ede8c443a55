"""The sheet case: verification of the laser-drilling model against known answers.

Given small sheets built from the shipped scenes, when they run, then flux, losses,
energy, normals and the removal update match exact or hand-checked values.
"""

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.special import erf, erfc

import psph
from psph import effects, labels
from psph.cases import sheet
from psph.parallel import world

SELF = world().split(world().rank)  # each rank runs these serial tests on its own


def config(name="laser_27k", *overrides, **sections):
    cfg = psph.load(name, ['output.dir=""', *overrides]).config
    return replace(cfg, **sections) if sections else cfg


def only(cfg, **named):
    """``cfg`` with exactly the effects in ``named`` (name -> params or True for the
    scene's own parameters)."""
    chosen = {}
    for name, params in named.items():
        chosen[name] = getattr(cfg.effects, name) if params is True else params
        if chosen[name] is None:
            chosen[name] = effects.parameter_classes()[name]()
    return replace(cfg, effects=sheet.Effects(**chosen))


# --- flat plate (validation.md section 3) ---------------------------------------------
def ierfc_solution(depth, t, q, material):
    k, alpha, t0 = material.conductivity, material.diffusivity, material.initial_temperature
    x = depth / (2.0 * math.sqrt(alpha * t))
    ierfc = np.exp(-x * x) / math.sqrt(math.pi) - x * erfc(x)
    return t0 + 2.0 * q / k * math.sqrt(alpha * t) * ierfc


def flat_plate_error(dx):
    cfg = config("flat_plate", f"domain.dx={dx}")
    result = sheet.run(cfg, SELF, keep_fields=True)
    f, s = result["fields"], result["summary"]
    q = cfg.effects.laser.peak_intensity
    exact = ierfc_solution(cfg.domain.lz - f["position"][:, 2], s["t_end"], q, cfg.material)
    rise = exact.max() - cfg.material.initial_temperature
    e = (f["temperature"] - exact) / rise
    area = cfg.domain.lx * cfg.domain.ly
    return math.sqrt(np.mean(e * e)), np.abs(e).max(), s, q * area * s["t_end"]


def test_flat_plate_matches_erfc_and_converges():
    coarse_l2, coarse_max, _, _ = flat_plate_error(5e-6)
    fine_l2, fine_max, s, energy_in = flat_plate_error(2.5e-6)
    assert fine_l2 < 0.6 * coarse_l2 and fine_max < 0.7 * coarse_max
    assert fine_l2 < 6e-3 and fine_max < 4e-2  # of the surface temperature rise
    # stored energy = q * area * t (no removal, no losses)
    assert s["energy"]["stored"] == pytest.approx(energy_in, rel=1e-10)
    assert s["energy"]["absorbed"] == pytest.approx(energy_in, rel=1e-12)


# --- energy balance (validation.md section 4) -----------------------------------------
@pytest.mark.parametrize("scheme", ["BSH", "PSE"])
@pytest.mark.parametrize("all_effects", [False, True])
def test_energy_balance_is_exact_with_one_conservative_scheme(scheme, all_effects):
    cfg = config("laser_27k", f"numerics.scheme={scheme}", f"numerics.surface_scheme={scheme}")
    if not all_effects:
        cfg = only(cfg, laser=True)
    s = sheet.run(cfg, SELF)["summary"]
    e = s["energy"]
    assert e["relative_residual"] <= 1e-10
    if all_effects:
        assert e["lost"] > 0 and e["removed_energy"] > 0 and s["labels"]["removed"] > 0
    else:
        assert e["lost"] == 0 and e["removed_energy"] == 0
        assert e["stored"] == pytest.approx(e["absorbed"], rel=1e-10)


def test_mixed_schemes_report_their_residual():
    s = sheet.run(config("laser_27k", "time.end=30e-6", "effects.laser.end=30e-6"), SELF)["summary"]
    assert (s["scheme"], s["surface_scheme"]) == ("FMFS", "PSE")
    assert 1e-8 < s["energy"]["relative_residual"] < 0.5


# --- absorbed power and losses --------------------------------------------------------
def laser_sim(dx=2.5e-6, **laser):
    cfg = config("laser_27k", f"domain.dx={dx}", "domain.lz=10e-6", "numerics.scheme=PSE")
    cfg = only(cfg, laser=replace(cfg.effects.laser, **laser))
    return cfg, sheet.Simulation(cfg, SELF)


def analytic_face_power(cfg, peak):
    r_b = cfg.effects.laser.beam_radius
    half_x, half_y = cfg.domain.lx / 2, cfg.domain.ly / 2
    s2 = math.sqrt(2.0)
    return peak * math.pi * r_b**2 / 2 * erf(s2 * half_x / r_b) * erf(s2 * half_y / r_b)


@pytest.mark.parametrize("profile, factor", [("as_printed", 0.5), ("normalised", 1.0)])
def test_absorbed_power_on_a_flat_top_face(profile, factor):
    cfg, sim = laser_sim(profile=profile)
    laser = sim.effects[0]
    expected = analytic_face_power(cfg, laser.params.peak_intensity)
    assert laser.power == pytest.approx(expected, rel=0.01)
    p = cfg.effects.laser
    assert expected == pytest.approx(factor * p.absorptivity * p.power, rel=1e-3)
    # every top-face particle absorbs, with n_z = 1 away from the face's edges
    nx, ny, nz = sim.lattice.counts
    assert laser.index.size == nx * ny


def test_loss_from_a_uniformly_hot_box():
    cfg = config("laser_27k", "domain.lx=30e-6", "domain.ly=40e-6", "domain.lz=20e-6",
                 "material.initial_temperature=1000.0", "numerics.scheme=PSE", "time.end=1e-6")
    cfg = only(cfg, convection=True, radiation=True)
    row = sheet.run(cfg, SELF)["series"][0]
    d = cfg.domain
    area = 2 * (d.lx * d.ly + d.ly * d.lz + d.lx * d.lz)
    c, r = cfg.effects.convection, cfg.effects.radiation
    q_l = c.coefficient * (1000.0 - c.ambient) + r.emissivity * r.stefan_boltzmann * (
        1000.0**4 - r.ambient**4)
    assert row["lost_power"] == pytest.approx(q_l * area, rel=0.02)


# --- normals --------------------------------------------------------------------------
@pytest.mark.parametrize("method", ["void", "labels"])
def test_normal_of_a_flat_top_face_is_vertical(method):
    _, sim = laser_sim(dx=5e-6, normals=method)
    laser = sim.effects[0]
    ijk = sim.ijk[laser.index]
    nx, ny, _ = sim.lattice.counts
    inner = (ijk[:, 0] > 2) & (ijk[:, 0] < nx - 3) & (ijk[:, 1] > 2) & (ijk[:, 1] < ny - 3)
    assert inner.sum() > 100
    np.testing.assert_allclose(laser.normal_z[inner], 1.0, atol=0.03)


def test_normals_tilt_inside_a_cone_shaped_hole():
    # a cone opening upwards with half-angle 45 degrees: its wall's normal has n_z = sin 45
    cfg = config("laser_27k", "domain.dx=2.5e-6", "domain.lx=100e-6", "domain.ly=100e-6",
                 "domain.lz=60e-6", "numerics.scheme=PSE")
    cfg = only(cfg, laser=True)
    sim = sheet.Simulation(cfg, SELF)
    laser = sim.effects[0]
    p = sim.particles.positions
    r = np.hypot(p[:, 0] - 50e-6, p[:, 1] - 50e-6)
    apex = 10e-6
    theta = math.radians(45.0)
    inside = r < (p[:, 2] - apex) * math.tan(theta)
    op = sim.operator
    labels.mark_candidates(op.ptr, op.end, op.col, np.arange(op.n_rows), inside.astype(np.uint8),
                           sim.label, sim.ijk, True, np.zeros(op.n_rows, dtype=np.bool_))
    sim.label[inside] = labels.REMOVED
    laser.refresh()
    rows = laser.index
    rr = r[rows]
    wall = (rr > 10e-6) & (rr < 35e-6) & ~inside[rows]
    assert wall.sum() > 50
    normal = laser.normals(rows[wall])
    np.testing.assert_allclose(np.median(normal[:, 2]), math.sin(theta), atol=0.05)
    radial = ((p[rows[wall], 0] - 50e-6) * normal[:, 0] + (p[rows[wall], 1] - 50e-6)
              * normal[:, 1]) / rr[wall]
    np.testing.assert_allclose(np.median(radial), -math.cos(theta), atol=0.05)


# --- removal and labels ---------------------------------------------------------------
@pytest.mark.parametrize("rule", ["nearest", "support"])
def test_one_particle_reaching_the_melting_point(rule):
    cfg = config("laser_27k", "domain.lx=40e-6", "domain.ly=40e-6", "domain.lz=40e-6",
                 "numerics.scheme=FMFS", "numerics.chi=0.01")
    cfg = only(cfg, removal=replace(cfg.effects.removal, candidates=rule))
    sim = sheet.Simulation(cfg, SELF)
    before = sim.label.copy()
    centre = int(np.flatnonzero((sim.ijk == [4, 4, 4]).all(axis=1))[0])
    sim.field[centre] = 2.0 * cfg.material.melting_temperature
    row = sim.step()
    assert row["n_removed"] == 1 and sim.label[centre] == labels.REMOVED
    offsets = np.abs(sim.ijk - sim.ijk[centre])
    if rule == "nearest":
        near = (offsets.max(axis=1) == 1)
    else:
        d = np.linalg.norm(sim.particles.positions - sim.particles.positions[centre], axis=1)
        near = (d < 2 * sim.operator.h) & (d > 0)
    changed = np.flatnonzero(sim.label != before)
    expected = np.flatnonzero(near & (before == labels.INTERIOR))
    assert set(changed) == set(expected) | {centre}
    assert (sim.label[expected] == labels.SURFACE).all()
    assert sim.removed_time[centre] == pytest.approx(sim.dt)
    # no row reads the removed particle any more ...
    assert not np.any(sim.operator.col[_used_slots(sim.operator)] == centre)
    # ... so poisoning it changes nothing
    sim.field[centre] = np.nan
    sim.step()
    live = sim.label != labels.REMOVED
    assert np.isfinite(sim.field[live]).all()


def _used_slots(op):
    return np.concatenate([np.arange(op.ptr[i], op.end[i]) for i in range(op.n_rows)])


# --- watchdog -------------------------------------------------------------------------
def test_watchdog_stops_an_unstable_run_and_keeps_its_output(tmp_path):
    cfg = config("laser_27k", "numerics.chi=2.0", "numerics.accept_unstable=true",
                 "numerics.scheme=PSE", f"output.dir={str(tmp_path)!r}")
    with pytest.raises(sheet.WatchdogError) as info:
        sheet.run(cfg, SELF)
    message = str(info.value)
    for word in ("step", "gid", "label", "conduction", "laser", "K/s"):
        assert word in message
    assert (tmp_path / "failure.json").exists() and (tmp_path / "fields_at_failure.npz").exists()
    lines = (tmp_path / "diagnostics.csv").read_text().splitlines()
    assert len(lines) >= 2
    assert not (tmp_path / "summary.json").exists()


def test_chi_above_the_stability_limit_is_refused():
    with pytest.raises(sheet.SetupError, match="numerics.chi = 2.0 is above the stability"):
        sheet.Simulation(config("laser_27k", "numerics.chi=2.0"), SELF)


# --- only the effects a scene calls for -----------------------------------------------
def test_absent_effects_are_never_built():
    before = effects.BUILT.copy()
    cfg = only(config("laser_27k", "time.end=5e-6", "effects.laser.end=5e-6"), laser=True)
    s = sheet.run(cfg, SELF)["summary"]
    assert effects.BUILT["laser"] == before["laser"] + 1
    for name in ("convection", "radiation", "removal"):
        assert effects.BUILT[name] == before[name]
    assert s["effects"] == ["laser"]
    assert set(s["time"]["per_effect"]) == {"conduction", "laser"}


def test_effects_at_zero_strength_equal_absent_effects():
    base = config("laser_27k", "time.end=20e-6", "effects.laser.end=20e-6",
                  "numerics.scheme=PSE")
    c = base.effects
    zero = replace(base, effects=sheet.Effects(
        laser=c.laser, removal=c.removal,
        convection=replace(c.convection, coefficient=0.0),
        radiation=replace(c.radiation, emissivity=0.0)))
    absent = only(base, laser=True, removal=True)
    a = sheet.run(zero, SELF, keep_fields=True)
    b = sheet.run(absent, SELF, keep_fields=True)
    np.testing.assert_allclose(a["fields"]["temperature"], b["fields"]["temperature"],
                               rtol=1e-13, atol=0)
    np.testing.assert_array_equal(a["fields"]["label"], b["fields"]["label"])
    assert a["summary"]["effects"] == ["laser", "convection", "radiation", "removal"]
    assert b["summary"]["effects"] == ["laser", "removal"]
    # and a laser at zero power heats nothing
    dark = only(base, laser=replace(c.laser, power=0.0))
    f = sheet.run(dark, SELF, keep_fields=True)["fields"]
    assert np.all(f["temperature"] == base.material.initial_temperature)


def test_pulse_start_and_end():
    cfg = only(config("laser_27k", "time.end=20e-6", "numerics.scheme=PSE"),
               laser=replace(config().effects.laser, start=5e-6, end=10e-6))
    series = sheet.run(cfg, SELF)["series"]
    power = np.array([r["absorbed_power"] for r in series])
    t0 = np.array([r["time"] for r in series]) - series[0]["time"]  # step start times
    on = (t0 >= 5e-6 - 1e-12) & (t0 < 10e-6 - 1e-12)
    assert np.all(power[on] > 0) and np.all(power[~on] == 0)

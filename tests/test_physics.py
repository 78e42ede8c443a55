"""The physics beyond the seed: enthalpy with latent heats, k(T) and c(T) through the
Kirchhoff transform, the removal models, and `python -m psph verify`.

Given a material with latent heats or property tables, when its enthalpy is mapped to a
temperature and back, and when sheets are run with each removal model, then the maps
are exact to round-off at the phase limits, the energy ledger closes to round-off, a
removed particle takes exactly its threshold's enthalpy and the rest goes to its
neighbours, and every closed-form case of ``verify`` is within its tolerance.
"""

import json

import numpy as np
import pytest

from psph.geometry import labels
from psph.studies import suite as verify
from psph.cases import run as run_case
from psph.config.material import Material, builtin_materials, read_material
from psph.parallel import world
from psph.studies.verification import config, only, simulation
from psph.physics.thermo import Thermo

SELF = world().split(world().rank)
LATENT = ("material.solidus_temperature=1658", "material.liquidus_temperature=1723",
          "material.latent_heat_fusion=2.7e5", "material.boiling_temperature=3090",
          "material.latent_heat_vaporisation=7.45e6", "effects.enthalpy.latent_heat=true")


# --- the enthalpy and the Kirchhoff transform -------------------------------------------
def test_temperature_of_the_enthalpy_inverts_it_across_every_phase():
    m = Material(solidus_temperature=1658, liquidus_temperature=1723, latent_heat_fusion=2.7e5,
                 boiling_temperature=3090, latent_heat_vaporisation=7.45e6)
    th = Thermo(m)
    t = np.array([300.0, 1000.0, 1658.0, 1690.0, 1723.0, 2500.0, 3090.0])
    u = th.state(t)
    np.testing.assert_allclose(th.temperature(u, np.empty_like(u)), t, rtol=1e-14)
    c = m.heat_capacity
    # the mushy range holds L_f spread linearly, the boiling point L_v at one temperature
    assert th.state(1723.0) - th.state(1658.0) == pytest.approx(65.0 + 2.7e5 / c, rel=1e-14)
    assert (th.state(3090.0, after_step=True) - th.state(3090.0)) == pytest.approx(
        7.45e6 / c, rel=1e-14)
    mid = th.state(3090.0) + 3e6 / c
    assert th.temperature(np.array([mid]), np.empty(1))[0] == pytest.approx(3090.0, rel=1e-14)
    np.testing.assert_allclose(th.liquid_fraction(th.state(np.array([1600.0, 1690.5, 1800.0]))),
                               [0.0, 0.5, 1.0], atol=1e-12)


def test_kirchhoff_temperature_of_a_linear_conductivity():
    k0, beta = 20.0, 1e-3
    m = Material(conductivity_table=((300.0, k0), (2300.0, k0 * (1 + beta * 2000.0))))
    th = Thermo(m)
    t = np.linspace(300.0, 2300.0, 41)
    theta = th.kirchhoff(th.state(t), np.empty(t.size))
    exact = 300.0 + (t - 300.0) + beta * (t - 300.0) ** 2 / 2
    # the chord of the quadratic over 2000/256 K pieces: measured 1.2e-6 relative
    np.testing.assert_allclose(theta, exact, rtol=5e-6)
    assert th.max_diffusivity_ratio() == pytest.approx(3.0, rel=1e-12)  # k doubles, triples


def test_built_in_materials_load_and_cite_every_value():
    assert {"ss316l", "ti6al4v"} <= set(builtin_materials())
    for name in builtin_materials():
        data = read_material(name)
        m = Material(**data["material"])
        assert m.latent_heat_fusion > 0 and m.boiling_temperature > m.liquidus
        assert set(data["material"]) - {"initial_temperature"} <= set(data["sources"])


# --- energy and the removal models -------------------------------------------------------
@pytest.mark.parametrize("model", ["threshold", "melt", "vaporisation"])
def test_every_removal_model_closes_the_ledger(model):
    cfg = config("laser_27k", "time.end=60e-6", "effects.laser.end=60e-6", *LATENT,
                 f"effects.removal.model={model}")
    s = run_case(cfg, SELF)["summary"]
    assert s["labels"]["removed"] > 30
    # measured 2.5e-16 to 2.8e-15: round-off (the pair coupling, and every removed
    # particle's enthalpy in the ledger or passed on)
    assert s["energy"]["relative_residual"] < 2e-14


def test_a_vaporised_particle_leaves_its_threshold_enthalpy_and_passes_on_the_rest():
    cfg = config("laser_27k", "domain.lx=40e-6", "domain.ly=40e-6", "domain.lz=40e-6",
                 "numerics.chi=0.01", *LATENT, "effects.removal.model=vaporisation")
    cfg = only(cfg, enthalpy=True, removal=True)
    case, sim = simulation(cfg, SELF)
    removal = sim.effect("removal")
    hc = case.heat_capacity
    centre = int(np.flatnonzero((case.ijk == [4, 4, 4]).all(axis=1))[0])
    excess = 2e3  # K of state above the threshold
    sim.field[centre] = removal.threshold + excess
    before = float(np.dot(hc, sim.field[: sim.particles.n_owned]))
    row = sim.step()
    assert row["n_removed"] == 1 and case.label[centre] == labels.REMOVED
    t0 = cfg.material.initial_temperature
    near = np.flatnonzero((np.abs(case.ijk - case.ijk[centre]).max(axis=1) == 1))
    assert near.size == 26
    # the ledger's removed energy is the threshold's enthalpy, to round-off
    assert sim.context.ledger.removed == pytest.approx(hc[centre] * (removal.threshold - t0),
                                                       rel=1e-14)
    # the neighbours hold the excess (and what conduction gave them in one step)
    live = case.label[: sim.particles.n_owned] != labels.REMOVED
    after = float(np.dot(hc[live], sim.field[: sim.particles.n_owned][live]))
    assert after + hc[centre] * removal.threshold == pytest.approx(before, rel=1e-13)


def test_the_radiation_stiffness_enters_the_stable_step():
    """Radiation falls by ``4 eps sigma T^3 A / (rho c V)`` per kelvin: the stable step adds
    it (over alpha) to the operator's bound, at the hottest a run keeps (here T_m, no
    removal) and the most area per volume (a box corner, 6 / dx). On a coarse sheet
    (dx = 1 mm) it lowers the stable chi by 4.1%, to round-off of the formula."""
    from psph.physics.effects.losses import Radiation

    coarse = ("domain.dx=1e-3", "domain.lx=6e-3", "domain.ly=6e-3", "domain.lz=6e-3",
              "time.end=1.0", "effects.laser.end=1.0")
    cfg = config("laser_27k", *coarse)
    plain = simulation(only(cfg, laser=True), SELF)[1].stability
    hot = simulation(only(cfg, laser=True, radiation=True), SELF)[1].stability
    m, r = cfg.material, cfg.effects.radiation
    lam = 4 * r.emissivity * r.stefan_boltzmann * m.melting_temperature**3 * 6.0 / (
        m.density * m.heat_capacity * 1e-3)
    assert Radiation.stiffness(r, cfg) == pytest.approx(lam, rel=1e-14)
    shift = lam / m.diffusivity
    assert hot["source_shift"] == pytest.approx(shift, rel=1e-14)
    ratio = plain["spectral_bound"] / (plain["spectral_bound"] + shift)
    assert hot["chi_stable"] == pytest.approx(plain["chi_stable"] * ratio, rel=1e-12)
    assert 0.9 < ratio < 0.99


# --- python -m psph verify --------------------------------------------------------------
def test_verify_quick_passes_and_writes_its_rows(tmp_path):
    rows = verify.run(SELF, quick=True)
    assert {"stefan_one_phase", "steady_ablation", "conductivity_slab_kT",
            "gaussian_spot_semi_infinite"} <= {r["case"] for r in rows}
    bad = [r for r in rows if not r["ok"]]
    assert not bad, bad
    if SELF.is_root:
        out = tmp_path / "v.json"
        assert verify.main(["--quick", "--json", str(out)]) == 0
        data = json.loads(out.read_text())
        assert all(set(r) == {"case", "quantity", "dx", "error", "tolerance", "order", "ok"}
                   for r in data)

"""The stable time step from the operator's spectrum.

Given an assembled laser-sheet operator, when its largest eigenvalue magnitude is
estimated by the power method, then the estimate is within 2% below ARPACK's value and
the Gershgorin bound is above it; and when the sheet is stepped from a perturbed field
without sources, then at 0.95 times the estimated stable step the perturbation decays,
and at 1.2 times it grows until the watchdog stops the run. Three operators: FMFS with
Wendland (Euler), BSH with the cubic spline at h = dx (Euler), CSPM with the cubic
spline at h = 1.5 dx, stabilised (RK4).
"""

import numpy as np
import pytest
from scipy.sparse.linalg import eigs

from psph.cases import run as run_case
from psph.errors import SetupError, WatchdogError
from psph.numerics.lattice import hash_uniform
from psph.parallel import world
from psph.studies.verification import config, only
from psph.studies.verification import simulation as setup

SELF = world().split(world().rank)


def simulation(cfg, comm):
    """The set-up simulation of a sheet configuration."""
    return setup(cfg, comm)[1]

SMALL = ("domain.lx=60e-6", "domain.ly=60e-6", "domain.lz=60e-6")
OPERATORS = {
    "FMFS/wendland/1.5/euler": ("numerics.scheme=FMFS",),
    "BSH/cubic/1.0/euler": ("numerics.scheme=BSH", "numerics.kernel=cubic_spline",
                            "numerics.h_over_dx=1.0"),
    "CSPM/cubic/1.5/rk4": ("numerics.scheme=CSPM", "numerics.kernel=cubic_spline",
                           "numerics.h_over_dx=1.5", "numerics.integrator=rk4"),
}


def conduction_only(*overrides):
    return only(config("laser_27k", *SMALL, *overrides))


@pytest.mark.parametrize("name", OPERATORS)
def test_the_power_estimate_is_just_below_the_spectral_radius(name):
    sim = simulation(conduction_only(*OPERATORS[name]), SELF)
    st = sim.stability
    rho = np.abs(eigs(sim.operator.matrix(), k=4, which="LM", tol=1e-10,
                      return_eigenvectors=False)).max()
    assert 0.98 * rho <= st["power_estimate"] <= rho * (1 + 1e-9)
    assert st["gershgorin_bound"] >= rho * (1 - 1e-12)
    assert rho <= st["spectral_bound"] <= 1.05 * rho


def perturbed_run(overrides, chi, steps):
    """Max |T - T0| after ``steps`` steps from T0 + a hashed perturbation of 1 K."""
    cfg = conduction_only(*overrides, f"numerics.chi={chi!r}", "numerics.accept_unstable=true")
    sim = simulation(cfg, SELF)
    n = sim.particles.n_owned
    t0 = cfg.material.initial_temperature
    sim.field[:n] = t0 + hash_uniform(sim.particles.gid[:n], 7)
    for _ in range(steps):
        sim.step()
    return float(np.abs(sim.field[:n] - t0).max())


@pytest.mark.parametrize("name", OPERATORS)
def test_the_step_is_stable_at_095_and_grows_at_12_times_the_estimate(name):
    chi_stable = simulation(conduction_only(*OPERATORS[name]), SELF).stability["chi_stable"]
    assert perturbed_run(OPERATORS[name], 0.95 * chi_stable, 400) < 1.0
    with pytest.raises(WatchdogError):
        perturbed_run(OPERATORS[name], 1.2 * chi_stable, 400)


def test_the_gershgorin_estimate_alone_is_safe_but_pessimistic():
    power = simulation(conduction_only(), SELF).stability
    bound = simulation(conduction_only("numerics.stability_estimate=gershgorin"),
                       SELF).stability
    assert bound["power_estimate"] is None
    assert bound["chi_stable"] == pytest.approx(power["chi_stable_gershgorin"])
    assert bound["chi_stable"] < 0.8 * power["chi_stable"]


def test_a_chi_above_the_limit_is_refused_with_the_limit_in_the_message():
    chi_stable = simulation(conduction_only(), SELF).stability["chi_stable"]
    with pytest.raises(SetupError, match=r"numerics\.chi = .* above the stability limit"):
        simulation(conduction_only(f"numerics.chi={1.1 * chi_stable!r}"), SELF)
    lowered = simulation(conduction_only(f"numerics.chi={1.1 * chi_stable!r}",
                                         "numerics.auto_chi=true"), SELF).stability
    assert 0.99 * chi_stable <= lowered["chi"] <= chi_stable


def test_rkc_takes_as_many_stages_as_a_large_step_needs():
    """At four times Euler's stable chi, RKC picks the fewest stages whose interval covers
    the spectral bound: the perturbation decays; with too few stages it grows."""
    chi = 4 * simulation(conduction_only(), SELF).stability["chi_stable"]
    rkc = ("numerics.integrator=rkc",)
    st = simulation(conduction_only(*rkc, f"numerics.chi={chi!r}"), SELF).stability
    assert st["stages"] >= 3 and st["chi_stable"] >= chi
    assert perturbed_run(rkc, chi, 200) < 1.0
    with pytest.raises(SetupError, match="above the stability limit"):
        simulation(conduction_only(*rkc, "numerics.rkc_stages=2",
                                         f"numerics.chi={chi!r}"), SELF)
    with pytest.raises(WatchdogError):
        perturbed_run((*rkc, "numerics.rkc_stages=2"), chi, 200)


def test_rkc_keeps_the_energy_ledger_exact():
    """With one conservative scheme on every row, the ledger built from RKC's stage
    weights balances to round-off, as for Euler and RK4."""
    cfg = config("laser_27k", *SMALL, "numerics.scheme=PSE", "numerics.integrator=rkc",
                 "numerics.chi=1.5", "time.end=40e-6")
    result = run_case(only(cfg, laser=True), SELF)
    assert result["summary"]["stability"]["stages"] >= 2
    assert abs(result["summary"]["energy"]["relative_residual"]) < 1e-12

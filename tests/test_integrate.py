"""Time stepping: exact landing on the end time, and the integrators' orders."""

import math

import numpy as np
import pytest

from psph.numerics.integrate import RKC, diffusion_time_step, make_integrator, plan_steps


def test_last_step_lands_on_the_end_time():
    steps, dt = plan_steps(0.1, 0.3, diffusion_time_step(0.25, 0.25, 1.0))
    assert steps == 13  # 0.2 / 0.015625 = 12.8, rounded up
    assert dt <= 0.015625
    t = 0.1
    for n in range(steps):
        t = 0.1 + (n + 1) * dt
    assert t == pytest.approx(0.3, abs=1e-15)
    # a whole number of steps is not given an extra one
    assert plan_steps(0.0, 1.0, 0.25) == (4, 0.25)
    with pytest.raises(ValueError, match="must be after"):
        plan_steps(0.3, 0.1, 0.01)


@pytest.mark.parametrize("name, order, stages", [("euler", 1, 0), ("rk4", 4, 0), ("rkc", 2, 3),
                                                 ("rkc", 2, 8)])
def test_order_on_a_decaying_mode(name, order, stages):
    """dT/dt = -lambda (T - T_ghost-free): error falls as dt^order."""
    lam = 3.0

    def rate(field, t, out):
        out[:] = -lam * field[: out.shape[0]] + math.cos(t)

    def exact(t):
        # T' = -lam T + cos t, T(0) = 1
        a = lam / (lam * lam + 1)
        b = 1 / (lam * lam + 1)
        return (1 - a) * math.exp(-lam * t) + a * math.cos(t) + b * math.sin(t)

    errors = []
    for steps in (20, 40, 80):
        dt = 1.0 / steps
        field = np.ones(2)
        integ = make_integrator(name, 2, 2, stages)
        for n in range(steps):
            integ.step(field, n * dt, dt, rate)
        errors.append(abs(field[0] - exact(1.0)))
    rates = [math.log2(errors[k] / errors[k + 1]) for k in range(2)]
    assert min(rates) > order - 0.15


def test_unknown_integrator():
    with pytest.raises(ValueError, match="euler, rk4, rkc"):
        make_integrator("leapfrog", 1, 1)


@pytest.mark.parametrize("stages", [2, 3, 5, 10, 20])
def test_rkc_stability_interval_grows_with_the_square_of_the_stages(stages):
    """The stability polynomial of the s-stage RKC, evaluated by stepping dy/dt = z y once
    with dt = 1: |R(z)| <= 1 on [-beta(s), 0], and beta(s) is within 1% of
    2/3 (s^2 - 1)(1 - 2 eps / 15), about 0.65 s^2 (Verwer's estimate)."""
    beta = RKC.interval(stages)
    estimate = 2.0 / 3.0 * (stages**2 - 1) * (1 - 2 * RKC.damping / 15)
    assert abs(beta / estimate - 1) < 0.01

    def amplification(z):
        y = np.ones(1)
        RKC(1, 1, stages).step(y, 0.0, 1.0, lambda f, t, out: out.__setitem__(0, z * f[0]))
        return abs(y[0])

    inside = np.linspace(-beta * (1 - 1e-9), 0.0, 400)
    assert max(amplification(z) for z in inside) <= 1.0 + 1e-12
    assert amplification(-1.2 * beta) > 1.0  # the true edge lies up to 18% out (s = 3)
    assert RKC.stages_for(beta) == stages and RKC.stages_for(beta * 1.001) == stages + 1


def test_rkc_weights_integrate_a_constant_source_exactly():
    """The weights of the rate evaluations (used for the energy ledger) sum to 1, and the
    stage times end at 1: a source that is constant in time adds exactly dt."""
    for s in (2, 4, 9):
        integ = RKC(1, 1, s)
        assert sum(integ.weights) == pytest.approx(1.0, abs=1e-14)
        assert integ.c[s] == pytest.approx(1.0, abs=1e-14)
        y = np.zeros(1)
        integ.step(y, 0.0, 0.5, lambda f, t, out: out.__setitem__(0, 3.0))
        assert y[0] == pytest.approx(1.5, rel=1e-14)

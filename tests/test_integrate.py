"""Time stepping: exact landing on the end time, and the integrators' orders."""

import math

import numpy as np
import pytest

from psph.integrate import diffusion_time_step, make_integrator, plan_steps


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


@pytest.mark.parametrize("name, order", [("euler", 1), ("rk4", 4)])
def test_order_on_a_decaying_mode(name, order):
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
        integ = make_integrator(name, 2, 2)
        for n in range(steps):
            integ.step(field, n * dt, dt, rate)
        errors.append(abs(field[0] - exact(1.0)))
    rates = [math.log2(errors[k] / errors[k + 1]) for k in range(2)]
    assert min(rates) > order - 0.15


def test_unknown_integrator():
    with pytest.raises(ValueError, match="euler, rk4"):
        make_integrator("leapfrog", 1, 1)

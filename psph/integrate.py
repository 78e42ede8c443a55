"""Explicit time integrators and the time-step plan.

``rate(field, t, out)`` evaluates ``dT/dt`` for the owned particles into ``out`` and
sees to the ghosts of ``field`` itself (a halo exchange; the sheet case skips it for its
own state array, whose ghosts it keeps current between steps), so an integrator only
does owned-particle arithmetic, and must call ``rate`` on its state array only before
it changes it. Particles whose rate is always zero (empty operator rows,
e.g. a fixed outer layer) keep their values.
"""

from __future__ import annotations

import math

import numpy as np


def plan_steps(t_begin: float, t_end: float, dt_max: float) -> tuple[int, float]:
    """Step count and step size so that the last step lands exactly on ``t_end``.

    The count is rounded up, so ``dt <= dt_max``; a span that is a whole number of
    ``dt_max`` (to 1e-9 relative) is not given an extra step.
    """
    if not t_end > t_begin:
        raise ValueError(f"end time {t_end!r} must be after the start time {t_begin!r}")
    if not dt_max > 0:
        raise ValueError(f"the largest time step must be positive, got {dt_max!r}")
    span = t_end - t_begin
    steps = max(1, math.ceil(span / dt_max * (1.0 - 1e-9)))
    return steps, span / steps


def diffusion_time_step(chi: float, dx: float, alpha: float) -> float:
    """The seed's eq. (4) step, ``dt = chi dx^2 / alpha``."""
    return chi * dx * dx / alpha


class ForwardEuler:
    """``T <- T + dt f(T, t)``: one rate evaluation per step (the seed's choice)."""

    name = "euler"
    stages = 1
    # Weights of the rate evaluations in the update (for integrating source powers).
    weights = (1.0,)
    # Stability interval on the negative real axis: dt |lambda| <= 2.
    real_stability_limit = 2.0

    def __init__(self, n_owned: int):
        self.k = np.zeros(n_owned)

    def step(self, field, t, dt, rate):
        n = self.k.shape[0]
        rate(field, t, self.k)
        field[:n] += dt * self.k


class RK4:
    """Classical fourth-order Runge-Kutta: four rate evaluations per step."""

    name = "rk4"
    stages = 4
    weights = (1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0)
    # Stability interval on the negative real axis: dt |lambda| <= 2.785.
    real_stability_limit = 2.785

    def __init__(self, n_owned: int, n_local: int):
        self.k = [np.zeros(n_owned) for _ in range(4)]
        self.stage = np.zeros(n_local)

    def step(self, field, t, dt, rate):
        n = self.k[0].shape[0]
        k1, k2, k3, k4 = self.k
        y = self.stage
        base = field[:n]
        rate(field, t, k1)
        np.multiply(k1, 0.5 * dt, out=y[:n])
        y[:n] += base
        rate(y, t + 0.5 * dt, k2)
        np.multiply(k2, 0.5 * dt, out=y[:n])
        y[:n] += base
        rate(y, t + 0.5 * dt, k3)
        np.multiply(k3, dt, out=y[:n])
        y[:n] += base
        rate(y, t + dt, k4)
        k2 += k3
        k2 *= 2.0
        k1 += k4
        k1 += k2
        base += (dt / 6.0) * k1


INTEGRATORS = {"euler": ForwardEuler, "rk4": RK4}


def make_integrator(name: str, n_owned: int, n_local: int):
    """The integrator called ``name`` (``euler`` or ``rk4``)."""
    key = str(name).lower()
    if key == "euler":
        return ForwardEuler(n_owned)
    if key == "rk4":
        return RK4(n_owned, n_local)
    raise ValueError(f"unknown integrator {name!r}; choose one of {', '.join(INTEGRATORS)}")

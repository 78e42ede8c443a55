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


class RKC:
    """Second-order Runge-Kutta-Chebyshev with ``s`` stages (Sommeijer, Shampine and Verwer,
    J. Comput. Appl. Math. 88, 1998; damping ``eps = 2/13``): ``s`` rate evaluations a
    step, and a real stability interval ``beta(s) ~ 0.65 s^2`` that grows with the
    *square* of the stage count, so a stiff diffusion step costs ``~sqrt(dt)`` work
    instead of ``~dt``. :meth:`stages_for` gives the fewest stages for a step.

    Stages: ``Y_0 = y``, ``Y_1 = Y_0 + mu~_1 dt F_0``, and for ``j >= 2``
    ``Y_j = (1 - mu_j - nu_j) Y_0 + mu_j Y_{j-1} + nu_j Y_{j-2} + mu~_j dt F_{j-1}
    + gamma~_j dt F_0``, with ``F_k = f(Y_k, t + c_k dt)``; ``y <- Y_s``.
    """

    name = "rkc"
    damping = 2.0 / 13.0

    def __init__(self, n_owned: int, n_local: int, stages: int):
        if int(stages) < 2:
            raise ValueError(f"RKC needs at least 2 stages, got {stages!r}")
        self.stages = s = int(stages)
        self.mu, self.nu, self.mu_t, self.gamma_t, self.c, self.weights, self.beta = (
            self.coefficients(s))
        self.y0 = np.zeros(n_owned)
        self.f0 = np.zeros(n_owned)
        self.f = np.zeros(n_owned)
        self.work = [np.zeros(n_local) for _ in range(3)]

    @property
    def real_stability_limit(self) -> float:
        return self.beta

    @classmethod
    def chebyshev(cls, s: int, w: float):
        """``T_j(w), T_j'(w), T_j''(w)`` for ``j = 0..s``."""
        t, d, dd = np.zeros(s + 1), np.zeros(s + 1), np.zeros(s + 1)
        t[0], t[1], d[1] = 1.0, w, 1.0
        for j in range(2, s + 1):
            t[j] = 2 * w * t[j - 1] - t[j - 2]
            d[j] = 2 * t[j - 1] + 2 * w * d[j - 1] - d[j - 2]
            dd[j] = 4 * d[j - 1] + 2 * w * dd[j - 1] - dd[j - 2]
        return t, d, dd

    @classmethod
    def interval(cls, s: int) -> float:
        """``beta(s)``: the step is stable for ``dt |lambda| <= beta(s)`` on the real axis."""
        w0 = 1.0 + cls.damping / s**2
        _, d, dd = cls.chebyshev(s, w0)
        return (1.0 + w0) * dd[s] / d[s]

    @classmethod
    def stages_for(cls, x: float) -> int:
        """The fewest stages (at least 2) with ``beta(s) >= x``."""
        s = max(2, int(math.ceil(math.sqrt(max(x, 0.0) / 0.6))) - 2)
        while cls.interval(s) < x:
            s += 1
        return s

    @classmethod
    def coefficients(cls, s: int):
        w0 = 1.0 + cls.damping / s**2
        t, d, dd = cls.chebyshev(s, w0)
        w1 = d[s] / dd[s]
        b = np.zeros(s + 1)
        b[2:] = dd[2:] / d[2:] ** 2
        b[0] = b[1] = b[2]
        a = 1.0 - b * t
        mu, nu, mu_t, gamma_t = (np.zeros(s + 1) for _ in range(4))
        mu_t[1] = b[1] * w1
        for j in range(2, s + 1):
            mu[j] = 2 * b[j] * w0 / b[j - 1]
            nu[j] = -b[j] / b[j - 2]
            mu_t[j] = 2 * b[j] * w1 / b[j - 1]
            gamma_t[j] = -a[j - 1] * mu_t[j]
        # Y_j = Y_0 + dt sum_k C[j, k] F_k: the stage times c_j = sum_k C[j, k] and the
        # weights of the rate evaluations in the update (row s), for the energy ledger
        C = np.zeros((s + 1, s))
        C[1, 0] = mu_t[1]
        for j in range(2, s + 1):
            C[j] = mu[j] * C[j - 1] + nu[j] * C[j - 2]
            C[j, j - 1] += mu_t[j]
            C[j, 0] += gamma_t[j]
        c = C.sum(axis=1)
        beta = (1.0 + w0) / w1
        return mu, nu, mu_t, gamma_t, c, tuple(C[s]), beta

    def step(self, field, t, dt, rate):
        n = self.y0.shape[0]
        y0, f0, f = self.y0, self.f0, self.f
        y0[:] = field[:n]
        rate(field, t, f0)  # F_0, before field changes
        prev, cur, nxt = self.work
        prev[:n] = y0
        np.multiply(f0, self.mu_t[1] * dt, out=cur[:n])
        cur[:n] += y0
        for j in range(2, self.stages + 1):
            rate(cur, t + self.c[j - 1] * dt, f)
            mu, nu = self.mu[j], self.nu[j]
            out = nxt[:n]
            np.multiply(y0, 1.0 - mu - nu, out=out)
            out += mu * cur[:n]
            out += nu * prev[:n]
            out += (self.mu_t[j] * dt) * f
            out += (self.gamma_t[j] * dt) * f0
            prev, cur, nxt = cur, nxt, prev
        field[:n] = cur[:n]


INTEGRATORS = {"euler": ForwardEuler, "rk4": RK4, "rkc": RKC}


def make_integrator(name: str, n_owned: int, n_local: int, stages: int = 0):
    """The integrator called ``name`` (``euler``, ``rk4``, or ``rkc`` with ``stages``)."""
    key = str(name).lower()
    if key == "euler":
        return ForwardEuler(n_owned)
    if key == "rk4":
        return RK4(n_owned, n_local)
    if key == "rkc":
        return RKC(n_owned, n_local, stages)
    raise ValueError(f"unknown integrator {name!r}; choose one of {', '.join(INTEGRATORS)}")

FIXED_STAGES = {name: cls.stages for name, cls in INTEGRATORS.items()
                if isinstance(getattr(cls, "stages", None), int)}
"""Rate evaluations a step of each integrator with a fixed stage count (RKC's varies)."""

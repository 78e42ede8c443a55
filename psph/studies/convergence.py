"""The analysis behind the docs' figures: observed orders of convergence, power-law fits,
front velocities, Pareto fronts and the closed forms the laser page compares against.

One order estimator, :func:`power_law`: ``v(dx) = limit + coefficient dx^order``.

- With the limit known (an error against an exact answer: ``limit=0``), the order is the
  least-squares slope of ``log |v - limit|`` against ``log dx`` (``np.polyfit``); on two
  resolutions that is the two-point order ``log(e1 / e2) / log(dx1 / dx2)``.
- With the limit unknown (a quantity that converges to something no closed form gives),
  three resolutions fix the three parameters: the order solves
  ``(dx1^p - dx2^p) / (dx2^p - dx3^p) = (v2 - v1) / (v3 - v2)`` (``scipy.optimize.brentq``;
  ``log2(d12 / d23)`` when the dx halve), and more resolutions are fitted by least
  squares (``scipy.optimize.curve_fit``, started from the three coarsest's order and a
  few others).

Pure numpy and scipy on plain sequences: no MPI, no psph import, so the scripts, the
docs builder and the tests share it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

ORDERS = (1e-3, 8.0)  # the orders a fit with an unknown limit may find


@dataclass(frozen=True)
class PowerLaw:
    """``v(dx) = limit + coefficient * dx**order``."""

    order: float
    limit: float
    coefficient: float

    def __call__(self, dx):
        return self.limit + self.coefficient * np.asarray(dx, float) ** self.order


def power_law(dx, values, limit=None) -> PowerLaw | None:
    """The power law through ``values`` at the resolutions ``dx`` (see the module's
    docstring); None where it is undefined: fewer points than parameters, a value at or
    across the known limit, or (limit unknown) differences that change sign or shrink
    more slowly than any order in :data:`ORDERS` allows."""
    x = np.asarray(dx, float)
    v = np.asarray(values, float)
    if x.shape != v.shape or not (np.all(np.isfinite(x)) and np.all(np.isfinite(v))):
        return None
    if limit is not None:
        e = v - limit
        if len(x) < 2 or not (np.all(e > 0) or np.all(e < 0)):
            return None
        slope, intercept = np.polyfit(np.log(x), np.log(np.abs(e)), 1)
        return PowerLaw(float(slope), float(limit), float(np.sign(e[0]) * math.exp(intercept)))
    if len(x) < 3:
        return None
    order = np.argsort(-x)  # coarsest first
    x, v = x[order], v[order]
    p = _three_point_order(x[:3], v[:3])
    if len(x) == 3:
        if p is None:
            return None
        lim, c = _linear_part(x, v, p)
        return PowerLaw(p, lim, c)
    return _least_squares(x, v, [p] if p is not None else [])


def _least_squares(x, v, starts) -> PowerLaw | None:
    """The least-squares power law over four or more resolutions (``curve_fit``), from
    the three-point order and a few more starts; the best of them."""
    from scipy.optimize import curve_fit

    best = None
    for p0 in [*starts, 0.5, 1.0, 2.0, 4.0]:
        lim, c = _linear_part(x, v, p0)
        try:
            (lim, c, p), _ = curve_fit(lambda h, a, b, q: a + b * h**q, x, v, p0=(lim, c, p0),
                                       bounds=((-np.inf, -np.inf, ORDERS[0]),
                                               (np.inf, np.inf, ORDERS[1])))
        except RuntimeError:  # no convergence from this start
            continue
        law = PowerLaw(float(p), *_linear_part(x, v, float(p)))
        misfit = float(np.sum((law(x) - v) ** 2))
        if best is None or misfit < best[0]:
            best = (misfit, law)
    return None if best is None else best[1]


def _three_point_order(x, v) -> float | None:
    from scipy.optimize import brentq

    d12, d23 = v[1] - v[0], v[2] - v[1]
    if d12 == 0 or d23 == 0 or (d12 > 0) != (d23 > 0):
        return None
    ratio = d12 / d23

    def f(p):
        return (x[0] ** p - x[1] ** p) / (x[1] ** p - x[2] ** p) - ratio

    lo, hi = ORDERS
    if f(lo) * f(hi) > 0:
        return None
    return float(brentq(f, lo, hi, xtol=1e-12))


def _linear_part(x, v, p):
    """``(limit, coefficient)`` of the least-squares ``v = limit + coefficient x^p`` at a
    given order (they enter linearly)."""
    a = np.column_stack([np.ones_like(x), x**p])
    (lim, c), *_ = np.linalg.lstsq(a, v, rcond=None)
    return float(lim), float(c)


def observed_order(dx, values, limit=None) -> float | None:
    """The order of :func:`power_law` (None where it is undefined)."""
    law = power_law(dx, values, limit)
    return None if law is None else law.order


def orders_along(dx, values, points=2, limit=None) -> list[float | None]:
    """The observed order of every ``points`` successive resolutions, in the order given
    (two with a known limit, three without): one entry per window, by its last point."""
    return [observed_order(dx[k : k + points], values[k : k + points], limit)
            for k in range(len(values) - points + 1)]


def halving_orders(dx, values) -> list[tuple[float, float | None]]:
    """``(finest dx, order)`` of every three resolutions whose dx halve (the limit
    unknown: ``log2(d12 / d23)``)."""
    out = []
    n = len(dx)
    for a in range(n):
        for b in range(n):
            for c in range(n):
                if math.isclose(dx[b], dx[a] / 2) and math.isclose(dx[c], dx[b] / 2):
                    out.append((dx[c], observed_order([dx[a], dx[b], dx[c]],
                                                      [values[a], values[b], values[c]])))
    return out


def front_velocity(times, depths, lo=-math.inf, hi=math.inf) -> tuple[float | None, int]:
    """``(slope, points)`` of the least-squares line through the ``depths`` within
    ``[lo, hi]`` against ``times``: a front's velocity, fitted over a band of depths so
    that the steps of whole particles average out. The slope is None with fewer than 3
    points in the band or none that moved."""
    t, d = np.asarray(times, float), np.asarray(depths, float)
    inside = (d >= lo) & (d <= hi)
    n = int(np.count_nonzero(inside))
    if n < 3 or np.ptp(d[inside]) <= 0:
        return None, n
    return float(np.polyfit(t[inside], d[inside], 1)[0]), n


def pareto_front(points, x, y) -> list:
    """The items of ``points`` (mappings) that no other beats in both ``x`` and ``y``
    (smaller is better), ordered by ``x``; of equal points, the first."""
    front, best = [], math.inf
    for p in sorted(points, key=lambda p: (p[x], p[y])):
        if p[y] < best:
            front.append(p)
            best = p[y]
    return front


def loglog_crossing(xs, ys, target) -> tuple[float, bool] | None:
    """Where a falling ``y(x)`` reaches ``target``: ``(x, False)`` interpolated log-log
    between the neighbouring points, ``(x0, True)`` when the smallest ``x`` already
    meets it (an upper bound), None when no point does."""
    order = np.argsort(xs)
    x, y = np.asarray(xs, float)[order], np.asarray(ys, float)[order]
    if len(x) == 0:
        return None
    if y[0] <= target:
        return float(x[0]), True
    for k in range(len(x) - 1):
        if y[k + 1] <= target < y[k] and y[k + 1] > 0:
            f = math.log(target / y[k]) / math.log(y[k + 1] / y[k])
            return math.exp(math.log(x[k]) + f * math.log(x[k + 1] / x[k])), False
    return None


# --- closed forms of the laser model ------------------------------------------------------
def melt_front(intensity, rho, c_p, k, t_melt, t_0) -> dict:
    """The adiabatic front a flux ``intensity`` drives through a solid removed at
    ``t_melt`` without latent heat: its velocity ``q / (rho c_p (T_m - T_0))``, the
    thickness ``alpha / v`` of the thermal layer ahead of it, and the length
    ``k (T_m - T_0) / q`` whose ratio to dx compares what a surface particle conducts
    away with what it absorbs."""
    velocity = intensity / (rho * c_p * (t_melt - t_0))
    alpha = k / (rho * c_p)
    return {"velocity": velocity, "layer": alpha / velocity,
            "conduction_length": k * (t_melt - t_0) / intensity}

"""The analysis behind the docs (:mod:`psph.studies.convergence`) on synthetic data whose
answer is known: orders, fits, front velocities, Pareto fronts, crossings."""

from __future__ import annotations

import math

import numpy as np
import pytest

from psph.studies import convergence as cv

DX = np.array([1.0, 0.5, 0.25, 0.125, 0.0625])


def test_two_resolutions_give_the_two_point_order():
    assert cv.observed_order([0.2, 0.1], [4e-3, 1e-3], limit=0) == pytest.approx(2.0, abs=1e-12)
    assert cv.observed_order([3.0, 1.0], [0.9, 0.1], limit=0) == pytest.approx(2.0, abs=1e-12)
    assert cv.orders_along([1, 0.5, 0.25], [1, 0.25, 0.125], limit=0) == pytest.approx([2, 1])


def test_an_exact_power_law_is_recovered():
    law = cv.power_law(DX, 3.0 + 0.5 * DX**1.5)  # the limit unknown: five points
    assert (law.order, law.limit, law.coefficient) == pytest.approx((1.5, 3.0, 0.5), abs=1e-7)
    three = cv.power_law([5.0, 2.5, 1.25], [7.0 - 2 * 5.0**0.8, 7 - 2 * 2.5**0.8, 7 - 2 * 1.25**0.8])
    assert (three.order, three.limit, three.coefficient) == pytest.approx((0.8, 7.0, -2.0))
    # unequal ratios (the 672k run sits between 203k and 1.6M)
    x = [5.0, 2.5, 5 / 3, 1.25]
    assert cv.observed_order(x, [2 + x_**2 for x_ in x]) == pytest.approx(2.0, abs=1e-8)
    assert cv.orders_along(x, [2 + x_**2 for x_ in x], points=3) == pytest.approx([2.0, 2.0])


def test_the_order_under_noise_is_within_a_few_standard_errors():
    """Errors ``e = C dx^2 (1 + eps)``, eps normal with a relative sigma of 1%: then
    ``log e = log C + 2 log dx + eps`` to first order, and the least-squares slope has the
    standard error ``sigma / sqrt(sum (log dx - mean)^2)`` (0.0045 here). Over 200 draws
    the estimator is unbiased to well within that error, and each draw lies within 4 of
    them (a normal variable exceeds 4 sigma with probability 6e-5): a looser bound would
    hide a biased estimator, a tighter one would fail on honest noise."""
    rng = np.random.default_rng(21)
    sigma = 0.01
    log_dx = np.log(DX)
    stderr = sigma / math.sqrt(np.sum((log_dx - log_dx.mean()) ** 2))
    orders = np.array([cv.observed_order(DX, 0.3 * DX**2 * (1 + sigma * rng.standard_normal(5)),
                                         limit=0) for _ in range(200)])
    assert np.all(np.abs(orders - 2.0) < 4 * stderr)
    assert abs(orders.mean() - 2.0) < 4 * stderr / math.sqrt(200)
    assert orders.std() == pytest.approx(stderr, rel=0.25)


def test_an_unknown_limit_under_noise():
    """``v = 1 + dx^2 + noise`` with an absolute sigma of 1e-4 on five halving dx: the
    finest difference, ``dx_4^2 - dx_5^2 = 0.0117``, is 100 sigma, so the order is
    determined to about 1e-2 (a linearised error of the fit, measured here as the spread
    over the draws); the bound is 5 times that spread's scale."""
    rng = np.random.default_rng(5)
    laws = [cv.power_law(DX, 1 + DX**2 + 1e-4 * rng.standard_normal(5)) for _ in range(40)]
    orders = np.array([law.order for law in laws])
    limits = np.array([law.limit for law in laws])
    assert np.all(np.abs(orders - 2.0) < 0.05)
    assert np.all(np.abs(limits - 1.0) < 5e-4)
    assert abs(np.median(orders) - 2.0) < 0.01


def test_the_order_is_undefined_where_no_power_law_fits():
    assert cv.observed_order([1, 0.5, 0.25], [1.0, 2.0, 1.5]) is None  # differences change sign
    assert cv.observed_order([1, 0.5, 0.25], [1.0, 1.1, 1.3]) is None  # they grow
    assert cv.observed_order([1, 0.5], [1.0, 1.1]) is None  # two points, limit unknown
    assert cv.observed_order([1, 0.5], [0.1, -0.1], limit=0) is None  # across the limit
    assert cv.observed_order([1, 0.5], [0.1, math.nan], limit=0) is None


def test_halving_orders_are_log2_of_the_difference_ratio():
    x = [5.0, 2.5, 5 / 3, 1.25]
    v = [3.1, 3.4, 3.47, 3.5]
    ((finest, order),) = cv.halving_orders(x, v)
    assert finest == 1.25
    assert order == pytest.approx(math.log2((3.4 - 3.1) / (3.5 - 3.4)))


def test_front_velocity_of_a_staircase():
    """A front that moves at 3.8 m/s by whole layers of dx = 2.5 um (a staircase): the
    line through the depths in the band recovers the velocity to within the staircase's
    bias, half a layer over the band's duration."""
    v, dx = 3.8, 2.5e-6
    t = np.linspace(0, 60e-6, 601)
    depth = dx * np.floor(v * t / dx)
    slope, n = cv.front_velocity(t, depth, lo=20e-6, hi=200e-6)
    duration = (200e-6 - 20e-6) / v
    assert abs(slope - v) < 0.5 * dx / duration * 2
    assert n > 300
    assert cv.front_velocity(t, 1e-6 + v * t)[0] == pytest.approx(v, rel=1e-9)
    assert cv.front_velocity(t, depth, lo=1.0) == (None, 0)
    assert cv.front_velocity(t, np.full_like(t, 5e-6))[0] is None  # nothing moved


def test_pareto_front_of_a_known_set():
    pts = [{"c": 1, "e": 5, "k": "a"}, {"c": 2, "e": 3, "k": "b"}, {"c": 3, "e": 4, "k": "x"},
           {"c": 4, "e": 1, "k": "c"}, {"c": 2, "e": 6, "k": "y"}, {"c": 5, "e": 1, "k": "z"},
           {"c": 0.5, "e": 9, "k": "d"}]
    assert [p["k"] for p in cv.pareto_front(pts, "c", "e")] == ["d", "a", "b", "c"]
    assert cv.pareto_front([], "c", "e") == []


def test_loglog_crossing():
    xs, ys = [10, 100, 1000], [1e-2, 1e-4, 1e-6]  # y = x^-2
    assert cv.loglog_crossing(xs, ys, 1e-3)[0] == pytest.approx(10**1.5)
    assert cv.loglog_crossing(xs, ys, 1e-1) == (10.0, True)
    assert cv.loglog_crossing(xs, ys, 1e-7) is None


def test_melt_front_closed_form():
    r = cv.melt_front(intensity=2e10, rho=8000.0, c_p=500.0, k=20.0, t_melt=1300.0, t_0=300.0)
    assert r["velocity"] == pytest.approx(5.0)
    assert r["layer"] == pytest.approx(20.0 / 4e6 / 5.0)
    assert r["conduction_length"] == pytest.approx(1e-6)

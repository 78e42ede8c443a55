"""Kernels: normalisation, derivatives and lattice sums."""

import math

import numpy as np
import pytest
from scipy import integrate

from psph.numerics import kernels

KERNELS = list(kernels.KERNELS)


def radial(f, h, kid):
    """integral over space of a radial function f(r), split at r = h for the spline."""
    g = lambda r: f(r, h, kid) * 4.0 * math.pi * r * r  # noqa: E731
    a, _ = integrate.quad(g, 0.0, h, epsabs=1e-14, epsrel=1e-13)
    b, _ = integrate.quad(g, h, 2.0 * h, epsabs=1e-14, epsrel=1e-13)
    return a + b


@pytest.mark.parametrize("name", KERNELS)
@pytest.mark.parametrize("h", [0.3, 1.0, 2.5])
def test_integral_of_w_is_one(name, h):
    kid = kernels.kernel_id(name)
    assert abs(radial(kernels.w, h, kid) - 1.0) < 1e-6


@pytest.mark.parametrize("name", KERNELS)
def test_derivatives_match_finite_differences(name):
    kid = kernels.kernel_id(name)
    h = 0.7
    eps = 1e-6
    for r in np.linspace(0.01, 1.99 * h, 57):
        fd1 = (kernels.w(r + eps, h, kid) - kernels.w(r - eps, h, kid)) / (2 * eps)
        fd2 = (kernels.dw(r + eps, h, kid) - kernels.dw(r - eps, h, kid)) / (2 * eps)
        scale = kernels.norm(h, kid) / h**2
        assert abs(kernels.dw(r, h, kid) - fd1) < 1e-6 * scale * h
        assert abs(kernels.d2w(r, h, kid) - fd2) < 1e-6 * scale
        assert kernels.dw_over_r(r, h, kid) == pytest.approx(kernels.dw(r, h, kid) / r, rel=1e-12)


@pytest.mark.parametrize("name", KERNELS)
def test_support_and_limits(name):
    kid = kernels.kernel_id(name)
    h = 1.3
    for f in (kernels.w, kernels.dw, kernels.d2w, kernels.dw_over_r):
        assert f(2.0 * h, h, kid) == 0.0
        assert f(3.0 * h, h, kid) == 0.0
    # W' < 0 inside the support; (W'/r)(0) = W''(0): the Hessian is isotropic at r = 0
    assert all(kernels.dw(r, h, kid) < 0 for r in np.linspace(0.01, 1.99 * h, 20))
    assert kernels.dw_over_r(0.0, h, kid) == pytest.approx(kernels.d2w(0.0, h, kid))
    # continuity of the spline's pieces at q = 1
    if name == "cubic_spline":
        for f in (kernels.w, kernels.dw, kernels.d2w):
            assert f(h * (1 - 1e-12), h, kid) == pytest.approx(f(h * (1 + 1e-12), h, kid), rel=1e-9)


def lattice_offsets(m=4):
    k = np.arange(-m, m + 1)
    g = np.stack(np.meshgrid(k, k, k, indexing="ij"), -1).reshape(-1, 3).astype(float)
    return g


# |sum_j V W_ij - 1| on the unit lattice, bounds from the measured lattice sums
# (they shrink as h/dx grows; the largest, Wendland at h = dx, is 3.4%)
SUM_BOUNDS = {1.0: 0.035, 1.25: 0.015, 1.5: 0.0035}


@pytest.mark.parametrize("name", KERNELS)
@pytest.mark.parametrize("h", sorted(SUM_BOUNDS))
def test_lattice_sums(name, h):
    kid = kernels.kernel_id(name)
    g = lattice_offsets()
    r = np.linalg.norm(g, axis=1)
    wsum = sum(kernels.w(x, h, kid) for x in r)
    assert abs(wsum - 1.0) < SUM_BOUNDS[h]
    # gradient sums vanish by symmetry; -sum x (x) grad W approximates the identity
    grad = np.array([kernels.dw_over_r(x, h, kid) for x in r])[:, None] * g
    assert np.abs(grad.sum(axis=0)).max() < 1e-12
    m = -(g[:, :, None] * grad[:, None, :]).sum(axis=0)
    assert np.abs(m - np.eye(3)).max() < 0.03
    assert np.abs(m - np.diag(np.diag(m))).max() < 1e-12


def test_unknown_kernel_names_the_choices():
    with pytest.raises(ValueError, match="cubic_spline, wendland_quintic"):
        kernels.kernel_id("gaussian")

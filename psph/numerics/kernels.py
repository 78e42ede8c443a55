"""Smoothing kernels in 3D: cubic B-spline and Wendland quintic (C2).

Both have compact support of radius ``2h`` and are normalised so that
``integral W dV = 1`` over space (seed eqs. 7 and 8).

The Numba functions take ``(r, h, kernel)`` where ``kernel`` is one of the integer ids
below, and return

- ``w(r)``: the kernel value ``W``;
- ``dw(r)``: ``dW/dr``;
- ``d2w(r)``: ``d2W/dr2``;
- ``dw_over_r(r)``: ``(dW/dr) / r``, written without a division so that it has the
  finite limit ``d2W/dr2 (0)`` at ``r = 0``. The Hessian of ``W`` is
  ``d2w e e^T + dw_over_r (I - e e^T)``, so these two are all the schemes need.

The kernel vanishes, with its first derivative, at ``r = 2h``; the neighbour lists
therefore count only pairs with ``r < 2h`` (see :mod:`psph.numerics.neighbours`).
"""

from __future__ import annotations

import math

from numba import njit

CUBIC_SPLINE = 0
WENDLAND_QUINTIC = 1

KERNELS = {"cubic_spline": CUBIC_SPLINE, "wendland_quintic": WENDLAND_QUINTIC}
"""Legal kernel names and their ids."""

SUPPORT_FACTOR = 2.0
"""Support radius in units of h, for both kernels."""


def kernel_id(name: str) -> int:
    """Id of the kernel called ``name``; raises ``ValueError`` naming the legal choices."""
    try:
        return KERNELS[name]
    except KeyError:
        raise ValueError(
            f"unknown kernel {name!r}; choose one of {', '.join(sorted(KERNELS))}"
        ) from None


@njit(cache=True, inline="always")
def norm(h, kernel):
    """3D normalisation constant n_c: 1/(pi h^3) or 21/(16 pi h^3)."""
    if kernel == CUBIC_SPLINE:
        return 1.0 / (math.pi * h * h * h)
    return 21.0 / (16.0 * math.pi * h * h * h)


@njit(cache=True, inline="always")
def w(r, h, kernel):
    """Kernel value W(r)."""
    q = r / h
    if q >= 2.0:
        return 0.0
    c = norm(h, kernel)
    if kernel == CUBIC_SPLINE:
        if q < 1.0:
            return c * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
        t = 2.0 - q
        return c * 0.25 * t * t * t
    t = 1.0 - 0.5 * q
    t2 = t * t
    return c * t2 * t2 * (2.0 * q + 1.0)


@njit(cache=True, inline="always")
def dw_over_r(r, h, kernel):
    """(dW/dr)/r, finite at r = 0 where it equals d2W/dr2(0)."""
    q = r / h
    if q >= 2.0:
        return 0.0
    c = norm(h, kernel) / (h * h)
    if kernel == CUBIC_SPLINE:
        if q < 1.0:
            return c * (-3.0 + 2.25 * q)
        t = 2.0 - q
        return -0.75 * c * t * t / q
    t = 1.0 - 0.5 * q
    return -5.0 * c * t * t * t


@njit(cache=True, inline="always")
def dw(r, h, kernel):
    """First derivative dW/dr (negative inside the support, zero at r = 0 and r = 2h)."""
    return dw_over_r(r, h, kernel) * r


@njit(cache=True, inline="always")
def d2w(r, h, kernel):
    """Second derivative d2W/dr2."""
    q = r / h
    if q >= 2.0:
        return 0.0
    c = norm(h, kernel) / (h * h)
    if kernel == CUBIC_SPLINE:
        if q < 1.0:
            return c * (-3.0 + 4.5 * q)
        return 1.5 * c * (2.0 - q)
    t = 1.0 - 0.5 * q
    return -5.0 * c * t * t * (1.0 - 2.0 * q)

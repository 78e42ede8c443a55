"""Absorptivity of a surface for a ray (``physics-next.md`` section 4): Fresnel's from a
complex refractive index, for the ray tracer of the beam (issue 23).

For a metal of complex index ``N = n + i kappa`` and a ray at incidence angle ``theta``
(from the surface's normal), the amplitude reflection coefficients are

    ``r_s = (cos th - S) / (cos th + S)``,  ``r_p = (N^2 cos th - S) / (N^2 cos th + S)``,

``S = sqrt(N^2 - sin^2 th)`` (the root with a positive real part), and unpolarised (or
circularly polarised) light is absorbed in the fraction ``A = 1 - (|r_s|^2 + |r_p|^2) / 2``.
At normal incidence ``A = 4 n / ((n + 1)^2 + kappa^2)``; for a metal ``A`` rises towards
grazing incidence to a maximum near ``p``'s principal angle, then falls to 0 at 90 degrees.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def absorptivity_at(c, n, kappa):
    """``A`` at one incidence ``cos th = c`` (0 to 1) on a surface of index ``n + i kappa``
    (the root ``S`` taken with a non-negative real part)."""
    index2 = complex(n, kappa) ** 2
    root = (index2 - (1.0 - c * c)) ** 0.5
    if root.real < 0.0:
        root = -root
    r_s = (c - root) / (c + root)
    r_p = (index2 * c - root) / (index2 * c + root)
    return 1.0 - 0.5 * (abs(r_s) ** 2 + abs(r_p) ** 2)


@njit(cache=True)
def _absorptivities(c, n, kappa, out):
    for i in range(c.size):
        out[i] = absorptivity_at(c[i], n, kappa)


def fresnel_absorptivity(cos_theta, n: float, kappa: float) -> np.ndarray:
    """``A`` of unpolarised light at incidence ``cos_theta`` (the cosine between the ray's
    reverse and the outward normal, 0 to 1) on a surface of index ``n + i kappa``."""
    c = np.clip(np.asarray(cos_theta, dtype=np.float64), 0.0, 1.0)
    out = np.empty(c.size)
    _absorptivities(c.ravel(), float(n), float(kappa), out)
    return out.reshape(c.shape)


def normal_absorptivity(n: float, kappa: float) -> float:
    """``A(0) = 4 n / ((n + 1)^2 + kappa^2)``."""
    return 4.0 * n / ((n + 1.0) ** 2 + kappa * kappa)

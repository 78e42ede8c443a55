"""Closed-form cases of the beam's optics (issue 23; ``physics-next.md`` section 4).

- :func:`fresnel`: :func:`psph.physics.optics.fresnel_absorptivity` (complex arithmetic)
  against the real-arithmetic form of the same reflectances (Modest, *Radiative Heat
  Transfer*, the metal's ``rho_perp`` and ``rho_par`` through ``S = u + i v``), from 0 to
  89 degrees, and against ``4 n / ((n + 1)^2 + kappa^2)`` at normal incidence.
"""

from __future__ import annotations

import math

import numpy as np

from psph.physics.optics import fresnel_absorptivity, normal_absorptivity

INDICES = ((3.0, 4.0), (2.5, 3.5), (0.2, 6.0), (1.5, 0.0))
"""Test indices ``(n, kappa)``: two metals' orders of magnitude at 1 um, a good conductor
and a dielectric (formula checks, not material data)."""


def reflectances(theta, n, kappa) -> tuple[np.ndarray, np.ndarray]:
    """``(R_s, R_p)`` in real arithmetic: ``N^2 - sin^2 th = a + i b``, ``S = u + i v`` with
    ``u^2 = (|a + i b| + a) / 2``, ``v^2 = (|a + i b| - a) / 2``; ``R_s = ((cos th - u)^2 +
    v^2) / ((cos th + u)^2 + v^2)`` and ``R_p = R_s ((u - sin th tan th)^2 + v^2) / ((u +
    sin th tan th)^2 + v^2)`` (``theta`` under 90 degrees)."""
    theta = np.asarray(theta, dtype=np.float64)
    s, c = np.sin(theta), np.cos(theta)
    a = n * n - kappa * kappa - s * s
    b = 2.0 * n * kappa
    modulus = np.hypot(a, b)
    u = np.sqrt(0.5 * (modulus + a))
    v = np.sqrt(np.maximum(0.5 * (modulus - a), 0.0))
    r_s = ((c - u) ** 2 + v * v) / ((c + u) ** 2 + v * v)
    st = s * np.tan(theta)
    r_p = r_s * ((u - st) ** 2 + v * v) / ((u + st) ** 2 + v * v)
    return r_s, r_p


def fresnel(comm=None, dx=None) -> dict:
    """The largest difference of the absorptivity from the closed form over 0 to 89
    degrees (1 degree apart) and the test indices, and at normal incidence."""
    theta = np.radians(np.arange(0.0, 90.0))
    worst = normal = 0.0
    for n, kappa in INDICES:
        r_s, r_p = reflectances(theta, n, kappa)
        exact = 1.0 - 0.5 * (r_s + r_p)
        worst = max(worst, float(np.abs(fresnel_absorptivity(np.cos(theta), n, kappa)
                                        - exact).max()))
        normal = max(normal, abs(float(fresnel_absorptivity(1.0, n, kappa))
                                 - normal_absorptivity(n, kappa)))
    return {"error": max(worst, normal), "angles": worst, "normal": normal,
            "degrees": (0.0, 89.0), "indices": len(INDICES)}


def peak_angle(n, kappa) -> float:
    """The incidence angle (degrees) of the largest absorptivity, on a 0.01 degree grid."""
    theta = np.radians(np.arange(0.0, 90.0, 0.01))
    return math.degrees(float(theta[np.argmax(fresnel_absorptivity(np.cos(theta), n, kappa))]))

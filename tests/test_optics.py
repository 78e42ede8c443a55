"""Fresnel absorptivity of a surface for a ray (psph.physics.optics).

Given a complex index ``n + i kappa``, the unpolarised absorptivity from complex
arithmetic equals the real-arithmetic closed form at every angle below 90 degrees, equals
``4 n / ((n + 1)^2 + kappa^2)`` at normal incidence, vanishes at grazing incidence, has
no p reflection at Brewster's angle on a dielectric, and peaks near grazing on a metal.
"""

import math

import numpy as np
import pytest

from psph.physics.optics import fresnel_absorptivity, normal_absorptivity
from psph.studies import optics_cases


def test_the_absorptivity_is_the_closed_form_from_0_to_89_degrees():
    # 7.8e-16 measured over four indices, 90 angles: round-off of the two algebras
    r = optics_cases.fresnel()
    assert r["error"] < 1e-14


@pytest.mark.parametrize("n, kappa", optics_cases.INDICES)
def test_normal_and_grazing_incidence(n, kappa):
    assert fresnel_absorptivity(1.0, n, kappa) == pytest.approx(normal_absorptivity(n, kappa),
                                                                abs=1e-15)
    assert abs(fresnel_absorptivity(0.0, n, kappa)) < 1e-15


def test_a_dielectric_reflects_no_p_light_at_brewsters_angle():
    """At ``tan th = n`` ``r_p = 0``, so ``A = 1 - R_s / 2`` with ``R_s = ((cos th - u) /
    (cos th + u))^2``, ``u = sqrt(n^2 - sin^2 th)``."""
    n = 1.5
    th = math.atan(n)
    u = math.sqrt(n * n - math.sin(th) ** 2)
    r_s = ((math.cos(th) - u) / (math.cos(th) + u)) ** 2
    assert fresnel_absorptivity(math.cos(th), n, 0.0) == pytest.approx(1.0 - 0.5 * r_s,
                                                                      abs=1e-15)


def test_a_metal_absorbs_most_near_grazing_incidence():
    """For ``3 + 4i`` ``A`` rises from 0.375 at normal incidence to its peak at 75.45
    degrees (what multiple reflections on steep walls exploit), then falls to 0."""
    peak = optics_cases.peak_angle(3.0, 4.0)
    assert 70.0 < peak < 80.0
    a = fresnel_absorptivity(np.cos(np.radians([0.0, 45.0, peak, 89.0])), 3.0, 4.0)
    assert a[0] < a[1] < a[2] and a[3] < a[2]

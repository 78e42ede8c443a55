"""Long runs of the hard cases stay bounded (issue 5, item 4; bounds in
:mod:`psph.studies.boundedness`, the full-size runs in ``studies/long_runs.py``).

Given the jittered Gaussian-pulse cloud (dx = 0.5, the outer layer fixed and cold),
when a pulse runs without sources to t = 3.0, ten times the benchmark's end time, then
nothing goes non-finite, the temperature stays inside its initial range (below: within
the scheme's own benchmark error) and the energy never rises above its initial value
(the corrected schemes, which are not conservative: by at most 5%);
for every scheme with both kernels at h = 1.5 dx, with RK4, and for CSPM and ICSPM with
the cubic spline and Euler. Without the treatments the same CSPM run blows up, so the
cloud is a hard one. And the seed's "-" laser configurations at 27k particles (CSPM and
ICSPM, cubic spline, h = 1.5 dx) stay valid to ten times the pulse.
"""

import math

import pytest

from psph.cases import run as run_case
from psph.config.pulse import GaussianPulse
from psph.parallel import world
from psph.numerics.schemes import SCHEMES
from psph.studies import validity
from psph.studies.boundedness import long_pulse, violations
from psph.studies.verification import config

SELF = world().split(world().rank)
pytestmark = pytest.mark.slow  # long runs by design: ten times the benchmark's span


@pytest.mark.parametrize("kernel", ("cubic_spline", "wendland_quintic"))
@pytest.mark.parametrize("scheme", SCHEMES)
def test_a_jittered_pulse_stays_bounded_to_ten_times_the_benchmark(scheme, kernel):
    r = long_pulse(GaussianPulse.of(scheme=scheme, kernel=kernel, h_over_dx=1.5, dx=0.5), SELF)
    assert r["reached"] == pytest.approx(3.0)
    assert violations(r) == []


@pytest.mark.parametrize("scheme", ("CSPM", "ICSPM"))
def test_wide_cubic_cspm_and_icspm_stay_bounded_with_euler(scheme):
    r = long_pulse(GaussianPulse.of(scheme=scheme, kernel="cubic_spline", h_over_dx=1.5,
                                    dx=0.5, integrator="euler"), SELF)
    assert violations(r) == []


def test_without_the_treatments_the_same_run_blows_up():
    r = long_pulse(GaussianPulse.of(scheme="CSPM", kernel="cubic_spline", h_over_dx=1.5,
                                    dx=0.5, boundary_rows="scheme", stabilise=False), SELF)
    assert r["max_rise"] > 0.1 and violations(r)


@pytest.mark.parametrize("scheme", ("CSPM", "ICSPM"))
def test_the_seeds_unreliable_laser_runs_stay_valid_to_ten_times_the_pulse(scheme):
    cfg = config("laser_27k", f"numerics.scheme={scheme}", "numerics.kernel=cubic_spline",
                 "numerics.h_over_dx=1.5", "time.end=1.5e-3")
    s = run_case(cfg, SELF)["summary"]
    ex = s["extremes"]
    assert all(math.isfinite(v) for v in ex.values())
    assert validity.violations(s, cfg) == []
    # the bound is a real one: before removal the hottest particle is above T_m
    assert ex["max_temperature_before_removal"] > cfg.material.melting_temperature
    assert abs(s["energy"]["relative_residual"]) < 1e-2  # measured 4.9e-3 (FMFS/PSE mix)

"""The Gaussian-pulse benchmark against its exact solution: the issue's bars.

Wendland kernel, h = 1.5 dx, RK4, chi = 0.25. The observed L2 order between dx = 0.5
and dx = 0.25 must be >= 1.8 for all six schemes on the regular lattice and for the
corrected ones on the jittered lattice; at dx = 0.25 jittered FMFS <= 3.5e-4 and
ICSPM <= 7.5e-4 and <= CSPM.
"""

import math

import numpy as np
import pytest

from psph.cases.gaussian_pulse import GaussianPulse, exact, run
from psph.numerics.schemes import SCHEMES

_results = {}


def result(comm, **kw):
    key = tuple(sorted(kw.items()))
    if key not in _results:
        _results[key] = run(GaussianPulse.of(**kw), comm, keep_field=True)
    return _results[key]


def order(comm, scheme, arrangement):
    coarse = result(comm, scheme=scheme, arrangement=arrangement, dx=0.5)
    fine = result(comm, scheme=scheme, arrangement=arrangement, dx=0.25)
    return math.log2(coarse["L2"] / fine["L2"])


@pytest.mark.parametrize("scheme", SCHEMES)
def test_second_order_on_the_regular_lattice(comm, scheme):
    assert order(comm, scheme, "regular") >= 1.8


@pytest.mark.parametrize("scheme", ["RKPM", "CSPM", "ICSPM", "FMFS"])
def test_second_order_on_the_jittered_lattice(comm, scheme):
    assert order(comm, scheme, "jittered") >= 1.8


def test_accuracy_on_the_jittered_lattice(comm):
    fmfs = result(comm, scheme="FMFS", arrangement="jittered", dx=0.25)["L2"]
    icspm = result(comm, scheme="ICSPM", arrangement="jittered", dx=0.25)["L2"]
    cspm = result(comm, scheme="CSPM", arrangement="jittered", dx=0.25)["L2"]
    assert fmfs <= 3.5e-4
    assert icspm <= 7.5e-4
    assert icspm <= cspm


def test_icspm_equals_cspm_on_the_regular_lattice(comm):
    """ICSPM and CSPM differ only where a support is one-sided (G != 0): the rows next
    to the fixed outer layer, where the field is below 1e-7 of its peak. The benchmark's
    L2 errors agree to 1e-10 relative at dx = 0.25, and the fields to 1e-7 of the peak.
    (Row by row, full supports agree to 1e-10: tests/test_schemes.py.)"""
    a = result(comm, scheme="CSPM", arrangement="regular", dx=0.25)
    b = result(comm, scheme="ICSPM", arrangement="regular", dx=0.25)
    assert abs(a["L2"] - b["L2"]) <= 1e-10 * a["L2"]
    ta, tb = a["temperature"], b["temperature"]
    assert np.abs(ta - tb).max() <= 1e-7 * np.abs(ta).max()


def test_run_lands_on_tf_and_keeps_the_outer_layer(comm):
    r = result(comm, scheme="BSH", arrangement="regular", dx=0.5)
    assert r["t_end"] == pytest.approx(0.3, abs=1e-14)
    assert r["steps"] == 4  # 0.2 / (0.25 * 0.25) = 3.2 -> 4
    assert r["particles"] == 21**3 and r["updated"] == 19**3
    assert r["fallback"] == 0


def test_euler_converges_too(comm):
    errors = [result(comm, scheme="FMFS", arrangement="regular", dx=dx, integrator="euler",
                     chi=0.1)["L2"] for dx in (0.5, 0.25)]
    assert math.log2(errors[0] / errors[1]) >= 1.8


def test_exact_solution_is_normalised():
    """The exact pulse integrates to 1 (it is the heat kernel)."""
    g = np.linspace(-5, 5, 101)
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    assert np.sum(exact(x, 0.3)) * 0.1**3 == pytest.approx(1.0, rel=1e-9)


def test_the_result_reports_the_conditioning_of_the_correction_matrices(comm):
    """Min <= median <= max of the 1-norm condition numbers over every corrected row, none
    above the limit on this cloud, the fallback count; 1 for BSH (no matrix to invert)."""
    fmfs = run(GaussianPulse.of(scheme="FMFS", dx=1.0), comm)["conditioning"]
    assert 1.0 < fmfs["min"] <= fmfs["median"] <= fmfs["max"] < 1e8
    assert fmfs["over_limit"] == 0 and fmfs["fallback"] == 0
    bsh = run(GaussianPulse.of(scheme="BSH", dx=1.0), comm)["conditioning"]
    assert bsh["min"] == bsh["max"] == 1.0 and bsh["fallback"] == 0


def test_a_step_above_the_operators_limit_is_refused_and_auto_chi_lowers_it(comm):
    from psph.errors import UnstableStep

    with pytest.raises(UnstableStep, match=r"chi = 5\.0 is above the stability limit"):
        run(GaussianPulse.of(dx=1.0, chi=5.0), comm)
    r = run(GaussianPulse.of(dx=1.0, chi=5.0, auto_chi=True), comm)
    st = r["stability"]
    assert st["chi"] <= st["chi_stable"] < 5.0 and st["chi_requested"] == 5.0
    assert st["power_estimate"] <= st["spectral_bound"] <= st["gershgorin_bound"]
    assert math.isfinite(r["L2"]) and r["L2"] < 0.02  # measured 8.9e-3 at the lowered chi


def test_rkc_takes_the_stages_a_large_step_needs(comm):
    """Stable, not accurate: 4x Euler's step in 3 or more stages; the error grows with the
    step (3.4e-3 against Euler's 5.8e-4 at chi = 0.25: 5.9 times), but stays bounded."""
    euler = run(GaussianPulse.of(dx=0.5, integrator="euler"), comm)
    chi = 4.0 * euler["stability"]["chi_stable"]
    r = run(GaussianPulse.of(dx=0.5, integrator="rkc", chi=chi), comm)
    assert r["stability"]["stages"] >= 3 and r["stability"]["chi"] == chi
    assert 4.0 * euler["L2"] < r["L2"] < 8.0 * euler["L2"]


@pytest.mark.parametrize("key, value", [("boundary_rows", "mirror"), ("integrator", "rk2"),
                                        ("stability_estimate", "lanczos"),
                                        ("rkc_stages", 1)])
def test_bad_numerics_are_refused_with_the_choices(key, value):
    with pytest.raises(ValueError, match=repr(value)):
        GaussianPulse.of(**{key: value})


def test_the_treatments_are_reported_and_switch_off(comm):
    on = run(GaussianPulse.of(scheme="CSPM", dx=0.5), comm)
    off = run(GaussianPulse.of(scheme="CSPM", dx=0.5, boundary_rows="scheme", stabilise=False),
              comm)
    assert on["blend"] == 0.3 and on["blend_scheme"] == "FMFS" and on["boundary_rows_pse"] > 0
    assert off["blend"] == 0.0 and off["boundary_rows_pse"] == 0
    fmfs = run(GaussianPulse.of(scheme="FMFS", dx=0.5), comm)  # no growing modes: untouched
    assert fmfs["blend"] == 0.0 and fmfs["boundary_rows_pse"] == 0


def test_switching_a_needed_treatment_off_warns(comm):
    import logging

    class Keep(logging.Handler):
        def __init__(self):
            super().__init__(logging.WARNING)
            self.messages = []

        def emit(self, record):
            self.messages.append(record.getMessage())

    from psph.log import logger

    keep = Keep()
    log = logger(comm)  # configured first: configuring replaces its handlers
    log.addHandler(keep)
    try:
        run(GaussianPulse.of(scheme="CSPM", dx=1.0, stabilise=False), comm)
        assert any("positive real part in the jittered cloud's bulk" in m
                   for m in keep.messages)
        keep.messages.clear()
        run(GaussianPulse.of(scheme="FMFS", dx=1.0, stabilise=False, boundary_rows="scheme"),
            comm)
        run(GaussianPulse.of(scheme="RKPM", dx=1.0, stabilise=False), comm)  # Wendland: no mode
        assert not keep.messages  # FMFS needs neither treatment, RKPM here not the blend
        run(GaussianPulse.of(scheme="ICSPM", dx=1.0, boundary_rows="scheme"), comm)
        assert any("the one-sided rows (ICSPM)" in m for m in keep.messages)
    finally:
        log.removeHandler(keep)

"""How large the eigenvalues of an assembled operator get, and the stable time step.

An explicit integrator is stable on ``dT/dt = alpha L T`` when ``dt alpha |lambda| <=
S`` for every eigenvalue of ``L`` (``S``: the integrator's stability interval on the
negative real axis; the spectra here are real or nearly so). Two estimates of
``max |lambda|``:

- the **Gershgorin bound** ``max_i (|sum_j w_ij| + sum_j |w_ij|)``: one pass over the
  weights, never below ``max |lambda|``, but well above it on the laser operators;
- the **power method** on the distributed operator (the halo exchange and product of a
  time step; :data:`POWER_ITERATIONS` products): it approaches ``max |lambda|`` from
  below, within 2% on every operator the tests check.

How far each is from ARPACK's value on the laser study's operators is measured by
``studies/stability_figures.py`` (``docs/laser-model.md``, "Stability").

The stable step uses ``min(Gershgorin, POWER_MARGIN * power estimate)``, so it is
never optimistic while the power estimate is within 1/POWER_MARGIN of the truth, and
within 5% of the truth (tests/test_spectrum.py checks both, against ARPACK and by
running at 0.95 and 1.2 times the step).
"""

from __future__ import annotations

import math

import numpy as np

from psph.numerics.integrate import INTEGRATORS, RKC
from psph.numerics.lattice import hash_uniform

POWER_ITERATIONS = 60
POWER_MARGIN = 1.05
POWER_SEED = 20261213


def power_estimate(op, halo, comm, gid, iterations=POWER_ITERATIONS) -> float:
    """The power method's estimate of ``max |lambda|`` of ``op`` (collective).

    ``gid``: global ids of the owned rows; the start vector is a hash of them, so the
    estimate is the same on any number of ranks up to round-off. Empty rows (fixed
    particles) stay 0.
    """
    n = op.n_rows
    live = op.end > op.ptr[:-1]
    x = np.zeros(n + halo.n_ghost)
    x[:n] = np.where(live, hash_uniform(gid[:n], POWER_SEED), 0.0)
    y = np.zeros(n)
    norm = math.sqrt(comm.sum(float(np.dot(x[:n], x[:n]))))
    estimate = 0.0
    for _ in range(iterations):
        if norm == 0.0:
            return 0.0
        x[:n] /= norm
        halo.update(x)
        op.apply(x, y)
        x[:n] = y
        norm = math.sqrt(comm.sum(float(np.dot(y, y))))
        estimate = norm
    return estimate


def spectral_bounds(op, halo, comm, gid, power=True) -> dict:
    """``gershgorin_bound``, ``power_estimate`` (None without ``power``) and
    ``spectral_bound`` (the one the step uses) of ``op`` (collective)."""
    gershgorin = comm.max(op.stability_bound())
    estimate = power_estimate(op, halo, comm, gid) if power else None
    bound = gershgorin if estimate is None else min(gershgorin, POWER_MARGIN * estimate)
    return {"gershgorin_bound": gershgorin, "power_estimate": estimate,
            "spectral_bound": bound}


def chi_limits(st: dict, interval: float, dx: float) -> dict:
    """``st`` with the largest stable ``chi = dt alpha / dx^2`` of an integrator whose
    real stability interval is ``interval``: ``chi_stable`` (from the spectral bound) and
    ``chi_stable_gershgorin``."""

    def chi(b):
        return interval / (b * dx * dx) if b > 0 else math.inf

    return {**st, "stability_interval": interval, "chi_stable": chi(st["spectral_bound"]),
            "chi_stable_gershgorin": chi(st["gershgorin_bound"])}


def choose_chi(chi: float, st: dict, accept_unstable: bool, auto_chi: bool, what: str):
    """``(chi to run with, None)``, or ``(chi, message)`` when ``chi`` is above
    ``st["chi_stable"]`` and neither ``auto_chi`` (lower it to the limit, 3 significant
    digits, rounded down) nor ``accept_unstable`` allows it. ``what`` names the operator
    and the keys in the message."""
    limit = st["chi_stable"]
    if chi <= limit:
        return chi, None
    if auto_chi:
        digits = 2 - math.floor(math.log10(limit))
        return math.floor(limit * 10.0**digits) / 10.0**digits, None
    if accept_unstable:
        return chi, None
    how = ("power method" if st["power_estimate"] is not None else "Gershgorin bound")
    return chi, (f"chi = {chi!r} is above the stability limit chi <= {limit:.4g} of {what} "
                 f"(spectral bound {st['spectral_bound']:.4g} from the {how}; "
                 f"Gershgorin {st['gershgorin_bound']:.4g})")


def stable_chi(op, halo, comm, gid, settings, dx: float, what: str, keys: str = "",
               shift: float = 0.0):
    """The stability record of ``op`` for the integrator of ``settings`` at its ``chi``
    (collective; the same on every rank): :func:`spectral_bounds`, :func:`chi_limits`,
    ``stages`` (RKC: ``rkc_stages``, or the fewest stable at ``chi``; else None), ``chi``
    (what to run with, :func:`choose_chi`) and ``chi_requested``.

    ``settings`` has the attributes ``integrator``, ``chi``, ``rkc_stages``,
    ``stability_estimate``, ``accept_unstable`` and ``auto_chi`` (a scene's numerics).
    Returns ``(record, problem)``; ``problem`` is None or the message to refuse the run
    with, naming the keys with the prefix ``keys`` (e.g. ``"numerics."``).

    ``shift`` (1/m^2, >= 0): the sources' stiffness over the diffusivity, ``lambda_s /
    alpha``; a source whose rate falls by ``lambda_s`` per kelvin (radiation:
    ``4 eps sigma T^3 A / (rho c V)``) adds it to every eigenvalue's size at most, so it is
    added to both bounds (recorded as ``source_shift``)."""
    integrator, chi = settings.integrator, settings.chi
    st = spectral_bounds(op, halo, comm, gid, power=settings.stability_estimate == "power")
    if shift > 0.0:
        st = {**st, "gershgorin_bound": st["gershgorin_bound"] + shift,
              "spectral_bound": st["spectral_bound"] + shift}
    st["source_shift"] = float(shift)
    stages = None
    if integrator == "rkc":  # as many stages as chi needs, or the ones asked for
        need = chi * st["spectral_bound"] * dx * dx  # dt alpha |lambda|_max
        stages = settings.rkc_stages or RKC.stages_for(need)
        interval = RKC.interval(stages)
    else:
        interval = INTEGRATORS[integrator].real_stability_limit
    st = chi_limits(st, interval, dx)
    st["stages"] = stages
    run_chi, problem = choose_chi(chi, st, settings.accept_unstable, settings.auto_chi,
                                  f"the {integrator} integrator for {what}")
    if problem:
        problem = (f"{keys}{problem}; lower {keys}chi, or set {keys}auto_chi = true to "
                   f"lower it to the limit, or {keys}accept_unstable = true to run anyway")
    return {**st, "chi": run_chi, "chi_requested": chi}, problem

"""Long runs of the hard cases, and the bounds they must stay within (issue 5, item 4).

**Jittered Gaussian pulses far past the benchmark.** :func:`long_pulse` runs a pulse
configuration from ``t0`` to ``tf_long`` (default 3.0: ten times the benchmark's end
time 0.3, 14.5 times its span) without sources, sampling every :data:`SAMPLE_EVERY`
steps, and :func:`violations` checks it against these bounds:

- **finite:** no temperature becomes NaN or Inf;
- **maximum principle, above:** ``max T(t) <= max T(t0) (1 + 1e-12)``. Diffusion with
  a cold boundary never raises the peak; round-off is the only allowance;
- **maximum principle, below:** ``min T(t) >= min T(t0) - E``, with ``E`` the same
  configuration's own maximum error at the benchmark's end time (its ``Linf`` against
  the exact solution). A scheme whose weights are all positive (BSH, PSE) keeps the
  discrete maximum principle at a stable step and undershoots by nothing; the
  corrected schemes have negative weights and no discrete maximum principle, so an
  undershoot is a truncation error, and must not exceed the truncation error the
  scheme shows where an exact answer is known;
- **energy:** ``E(t) = sum_i V_i T_i`` over all particles. With the outer layer held
  at its (cold) initial value, energy can only leave the box, so ``E(t) <= E(t0)
  (1 + ENERGY_RISE[scheme])``: 1e-12 (round-off) for BSH and PSE, whose weights are
  symmetric (``V_i w_ij = V_j w_ji``), so the exchange between updated particles
  cancels exactly. The corrected schemes are not conservative: ``sum_i V_i lap T_i``
  differs from the boundary flux by a truncation error, and their energy rises by up to
  3.8% (RKPM, h = dx, dx = 0.5) and 0.7% (CSPM, ICSPM, FMFS, dx = 0.25) before the heat
  reaches the boundary (``docs/long-runs.md``); their bound is 5%, a drift of that
  size being the price of a corrected, non-conservative Laplacian. None of them drifts
  further: the energy then falls as heat leaves.

Every check is over every sample of the whole run.
"""

from __future__ import annotations

from psph.cases import gaussian_pulse

LONG_TF = 3.0
SAMPLE_EVERY = 5
MAX_RISE = 1e-12
ENERGY_RISE = {"BSH": 1e-12, "PSE": 1e-12, "RKPM": 0.05, "CSPM": 0.05, "ICSPM": 0.05,
               "FMFS": 0.05}


def long_pulse(config: gaussian_pulse.GaussianPulse, comm, tf_long: float = LONG_TF) -> dict:
    """The benchmark run of ``config`` (for its ``Linf``) and its run to ``tf_long``,
    with the sampled bounds (collective; the same dict on every rank)."""
    bench = gaussian_pulse.run(config, comm)
    long = gaussian_pulse.run(config.with_values(tf=tf_long), comm, bounds_every=SAMPLE_EVERY)
    h = long["history"]
    e0, top, bottom = h["energy"][0], h["max"][0], h["min"][0]
    num, lat = config.numerics, config.lattice
    return {
        "scheme": num.scheme, "kernel": num.kernel, "h_over_dx": num.h_over_dx,
        "dx": lat.dx, "integrator": num.integrator, "arrangement": lat.arrangement,
        "treated": num.stabilise and num.boundary_rows == "PSE",
        "tf_long": tf_long, "steps": long["steps"], "chi": long["stability"]["chi"],
        "benchmark_Linf": bench["Linf"], "benchmark_L2": bench["L2"],
        "max0": top, "min0": bottom,
        "max_rise": max(h["max"]) / top - 1.0,
        "undershoot": bottom - min(h["min"]),
        "energy_rise": max(h["energy"]) / e0 - 1.0,
        "energy_end": h["energy"][-1] / e0,
        "nonfinite": max(h["nonfinite"]),
        "reached": h["t"][-1],
        "time_loop": long["time_loop"],
        "history": h,
    }


def violations(r: dict) -> list[str]:
    """The bounds of the module docstring that the long run ``r`` breaks (empty: none)."""
    out = []
    if r["nonfinite"]:
        out.append(f"{r['nonfinite']} non-finite temperatures by t = {r['reached']:.4g}")
    if not r["max_rise"] <= MAX_RISE:
        out.append(f"max T rose by {r['max_rise']:.3e} of its initial value")
    if not r["undershoot"] <= r["benchmark_Linf"]:
        out.append(f"min T fell {r['undershoot']:.3e} below its initial value, more than "
                   f"the benchmark error {r['benchmark_Linf']:.3e}")
    if not r["energy_rise"] <= ENERGY_RISE[r["scheme"]]:
        out.append(f"energy rose by {r['energy_rise']:.3e} (bound "
                   f"{ENERGY_RISE[r['scheme']]:g})")
    return out


# The laser runs' energy ledger over a long run (``studies/long_runs.py``): a residual
# below ROUND_OFF is round-off (the averaged conductances) and has no drift bar; a larger
# one may change by at most RESIDUAL_GROWTH of its value at half time over the second half.
RESIDUAL_GROWTH = 0.1
ROUND_OFF = 1e-12

"""Long runs of the hard cases stay bounded (issue 5, item 4).

    source run/env.sh
    mpirun -n 2 .venv/bin/python studies/long_runs.py            # about 4 minutes
    mpirun -n 2 .venv/bin/python studies/long_runs.py --quick    # dx = 0.5, no 203k; out/
    mpirun -n 2 .venv/bin/python studies/long_runs.py --parts laser  # one part; the page
                                                                 # takes the other's CSV

1. **Jittered Gaussian pulses to t = 3.0**, ten times the benchmark's end time (the
   benchmark's dx = 0.25 cloud, 68,921 particles): every scheme, both kernels, h/dx in
   {1, 1.25, 1.5} with RK4 (the benchmark's integrator; chi = 0.25, lowered to the
   stability limit where the operator needs it), and Euler for CSPM and ICSPM
   at h = 1.5 dx with the cubic spline; each checked against the bounds of
   :mod:`psph.studies.boundedness`. For contrast, CSPM and ICSPM at h = 1.5 dx with the
   cubic spline are also run *raw* (no boundary treatment, no blend).
2. **The laser configurations the seed marks "-"**: the six at 203k particles run to
   450 us (three times the pulse, two thirds of it cooling) and the two at 27k to
   1.5 ms (ten times), all effects on, checked like the laser study
   (:mod:`psph.studies.validity`: finite; no live particle below min(T_0, T_inf) - 1 K;
   before removal, none above T_m + the largest one-step rise the sources give), and the energy
   ledger's residual, which the averaged conductances of the corrected schemes
   (``numerics.coupling = "auto"``) keep at round-off (below :data:`ROUND_OFF`). A run
   whose residual is above it (``coupling = "rows"``, each row its own weights) must not
   let it drift: over the second half of the run (long after the pulse, which ends at
   150 us) it may change by at most :data:`RESIDUAL_GROWTH` of its value at half time.

Writes ``docs/results/long_runs_pulse.csv``, ``docs/results/long_runs_laser.csv``,
``docs/figures/long_runs.png`` and ``docs/long-runs.md``.
"""

from __future__ import annotations

import argparse
import csv
import json
import pathlib
import sys
import time

import psph
from psph.studies.boundedness import (LONG_TF, RESIDUAL_GROWTH, ROUND_OFF, long_pulse,
                                      violations)
from psph.cases.gaussian_pulse import GaussianPulse
from psph.parallel import world
from psph.studies.validity import validity
from psph.numerics.schemes import SCHEMES
from psph.studies.results import read_csv
from psph.studies.seed import SEED

ROOT = pathlib.Path(__file__).resolve().parent.parent
KERNELS = ("cubic_spline", "wendland_quintic")
H_OVER_DX = (1.0, 1.25, 1.5)
PULSE_FIELDS = ["scheme", "kernel", "h_over_dx", "dx", "integrator", "treated", "steps",
                "chi", "benchmark_L2", "benchmark_Linf", "max_rise", "undershoot",
                "energy_rise", "energy_end", "nonfinite", "reached", "time_loop", "bounded",
                "violations"]
LASER_FIELDS = ["resolution", "kernel", "scheme", "h_over_dx", "time_end", "steps", "chi",
                "removed_volume_pct", "min_temperature", "max_temperature", "max_step_rise",
                "max_temperature_before_removal", "max_source_rise",
                "residual_at_half_time", "relative_residual", "residual_growth", "valid",
                "time_loop"]
LASER_ENDS = {"27k": 1.5e-3, "203k": 450e-6}


def pulse_configs(dx):
    for kernel in KERNELS:
        for h in H_OVER_DX:
            for scheme in SCHEMES:
                yield GaussianPulse.of(scheme=scheme, kernel=kernel, h_over_dx=h, dx=dx,
                                       integrator="rk4", auto_chi=True)
    for scheme in ("CSPM", "ICSPM"):
        yield GaussianPulse.of(scheme=scheme, kernel="cubic_spline", h_over_dx=1.5, dx=dx,
                               integrator="euler", auto_chi=True)
        yield GaussianPulse.of(scheme=scheme, kernel="cubic_spline", h_over_dx=1.5, dx=dx,
                               integrator="rk4", boundary_rows="scheme", stabilise=False)


def seed_dashes(resolutions):
    """The (resolution, kernel, scheme, h) the seed marks "-" (no removed volume)."""
    for (res, kernel), table in SEED.items():
        if res in resolutions:
            for scheme, (removed, _, _) in table.items():
                for h, v in zip(H_OVER_DX, removed):
                    if v is None:
                        yield res, kernel, scheme, h


def run_laser(comm, res, kernel, scheme, h):
    scene = psph.load(f"laser_{res}", [
        'output.dir=""', f"numerics.scheme={scheme}", f"numerics.kernel={kernel}",
        f"numerics.h_over_dx={h}", "numerics.auto_chi=true", f"time.end={LASER_ENDS[res]!r}"])
    result = psph.run(scene, comm)
    s = result["summary"]
    ex = s["extremes"]
    half = min(result["series"], key=lambda r: abs(r["time"] - 0.5 * LASER_ENDS[res]))
    r0, r1 = half["relative_residual"], s["energy"]["relative_residual"]
    growth = (r1 - r0) / abs(r0) if r0 else r1
    drift_ok = abs(r1) <= ROUND_OFF or abs(growth) <= RESIDUAL_GROWTH
    valid = validity(s, scene.config) and drift_ok
    return {"resolution": res, "kernel": kernel, "scheme": scheme, "h_over_dx": h,
            "time_end": LASER_ENDS[res], "steps": s["steps"], "chi": s["stability"]["chi"],
            "removed_volume_pct": s["removed_volume_pct"],
            "min_temperature": ex["min_temperature"], "max_temperature": ex["max_temperature"],
            "max_step_rise": ex["max_step_rise"],
            "max_temperature_before_removal": ex["max_temperature_before_removal"],
            "max_source_rise": ex["max_source_rise"],
            "residual_at_half_time": half["relative_residual"],
            "relative_residual": s["energy"]["relative_residual"], "residual_growth": growth,
            "valid": int(valid), "time_loop": s["time"]["loop"]}


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="dx = 0.5 pulses and no 203k runs")
    p.add_argument("--parts", nargs="+", choices=("pulse", "laser"), default=("pulse", "laser"),
                   help="run these; the page takes the other part from its CSV")
    args = p.parse_args()
    comm = world()
    dx = 0.5 if args.quick else 0.25
    start = time.perf_counter()
    pulses, histories = [], {}
    configs = list(pulse_configs(dx)) if "pulse" in args.parts else []
    for n, cfg in enumerate(configs, 1):
        r = long_pulse(cfg, comm)
        bad = violations(r)
        r["bounded"] = int(not bad)
        r["violations"] = "; ".join(bad)
        num = cfg.numerics
        histories[(num.scheme, num.kernel, num.h_over_dx, num.integrator, r["treated"])] = (
            r.pop("history"))
        pulses.append(r)
        if comm.is_root:
            print(f"[{n:2d}/{len(configs)}] pulse {num.scheme:5s} {num.kernel:16s} "
                  f"h={num.h_over_dx:<4} {num.integrator:5s} treated={r['treated']!s:5s}: "
                  f"{'bounded' if not bad else 'NOT bounded: ' + r['violations']}",
                  file=sys.stderr, flush=True)
    elapsed = {"pulse": time.perf_counter() - start} if configs else {}
    start = time.perf_counter()
    lasers = []
    dashes = list(seed_dashes(("27k",) if args.quick else ("27k", "203k")))
    for n, key in enumerate(dashes if "laser" in args.parts else [], 1):
        row = run_laser(comm, *key)
        lasers.append(row)
        if comm.is_root:
            print(f"laser {key}: valid {row['valid']}, residual "
                  f"{row['relative_residual']:.2e}", file=sys.stderr, flush=True)
    if lasers:
        elapsed["laser"] = time.perf_counter() - start
    if comm.is_root:
        write_outputs(pulses, histories, lasers, elapsed, comm.size, dx, args.quick)


def write_outputs(pulses, histories, lasers, elapsed, ranks, dx, quick):
    """``elapsed``: {part run this time: its seconds}; the seconds of the parts not run
    are kept from the last time (``docs/results/long_runs_elapsed.json``)."""
    results, figures = ROOT / "docs" / "results", ROOT / "docs" / "figures"
    if quick:  # a check, not the docs' figures
        results = figures = ROOT / "out" / "long_runs_quick"
        results.mkdir(parents=True, exist_ok=True)
    for name, fields, rows in (("long_runs_pulse", PULSE_FIELDS, pulses),
                               ("long_runs_laser", LASER_FIELDS, lasers)):
        if not rows:  # a part not run this time: keep its CSV, and use it for the page
            rows[:] = read_csv(results / f"{name}.csv")
            continue
        with open(results / f"{name}.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
            w.writeheader()
            w.writerows(rows)
    if histories:
        plot(histories, figures / "long_runs.png", dx)
    times = results / "long_runs_elapsed.json"
    known = json.loads(times.read_text()) if times.exists() else {}
    known.update({k: round(v, 1) for k, v in elapsed.items()}, ranks=ranks)
    times.write_text(json.dumps(known) + "\n")
    if not quick:
        from psph.studies.pages import long_runs  # the docs builder's page

        (ROOT / long_runs.PAGE).write_text(long_runs.page(results))
    print(f"wrote {results}/long_runs_*.csv, {figures}/long_runs.png"
          + ("" if quick else " and docs/long-runs.md"))


def plot(histories, path, dx):
    """Left: the peak, every cubic-spline h = 1.5 dx run with the raw ones (log scale: they
    blow up). Middle and right: the shipped runs alone, the peak against the free-space
    decay and the energy (linear; the minimum never moves, see the table)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    for (scheme, kernel, h, integrator, treated), hist in histories.items():
        if kernel != "cubic_spline" or h != 1.5:
            continue
        label = f"{scheme} {integrator}" + ("" if treated else " (raw)")
        style = "-" if treated else ":"
        e0, m0 = hist["energy"][0], hist["max"][0]
        axes[0].plot(hist["t"], [m / m0 for m in hist["max"]], style, label=label)
        if treated:
            axes[1].plot(hist["t"], [m / m0 for m in hist["max"]], style, label=label)
            axes[2].plot(hist["t"], [e / e0 for e in hist["energy"]], style, label=label)
    t = [x for x in next(iter(histories.values()))["t"]]
    axes[1].plot(t, [(t[0] / x) ** 1.5 for x in t], "k--", lw=1, label="free space (t0/t)^1.5")
    axes[1].legend(fontsize=7)
    for ax, title in zip(axes, ("max T / max T(t0), raw runs too",
                                "max T / max T(t0), shipped runs",
                                "energy / energy(t0), shipped runs")):
        ax.set_title(title)
        ax.set_xlabel("t")
        ax.grid(alpha=0.3)
    axes[0].set_yscale("log")
    axes[0].legend(fontsize=7)
    fig.suptitle(f"Jittered Gaussian pulse to t = {LONG_TF}, dx = {dx}, cubic spline, "
                 f"h = 1.5 dx (the benchmark ends at t = 0.3)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()

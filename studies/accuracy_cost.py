"""What accuracy costs in time: the accuracy-vs-cost study (issue 5, items 1 and 6).

    source run/env.sh
    .venv/bin/python studies/accuracy_cost.py                  # everything, about 20 minutes
    .venv/bin/python studies/accuracy_cost.py --parts report   # redraw from the CSVs
    .venv/bin/python studies/accuracy_cost.py --quick          # a smoke test into out/, 2 min

One command runs four parts (``--parts`` picks some) and writes ``docs/accuracy-vs-cost.md``:

- ``jit``: the JIT compilation a process pays the first time it runs a scheme, with an
  empty Numba cache (cold) and with the cache this part has just filled (warm): one fresh
  serial process each; ``docs/results/accuracy_cost_jit.csv``.
- ``pulse`` (``mpirun -n 2``): the Gaussian pulse for every scheme x kernel x h/dx in
  {1, 1.25, 1.5} x dx in {1, 0.5, 0.25} x {regular, jittered} x integrator (Euler and
  RK4 at the seed's chi = 0.25, RKC at chi = 1 with the fewest stable stages; each
  lowered to the stability limit where the operator needs it): L2 and Linf error against
  the exact solution, the time split into neighbour search, weight assembly, the stable
  step (power method), the time loop; memory of the assembled operator and of the
  transient neighbour list. Then a step-size sweep for each integrator on two
  operators, with the error against the exact solution and the time error alone
  (against the same operator stepped by RK4 at chi = 0.01).
  ``docs/results/accuracy_cost_pulse.csv``, ``..._pulse_integrators.csv``.
- ``laser`` (``mpirun -n 2``): the laser case at 27k and 203k particles for every scheme,
  kernel and h/dx, and at 672k for every scheme, with the error of the removed volume
  and the penetration depth against the finest run, 1.6M particles (FMFS, Wendland,
  h = 1.25 dx); then a step-size sweep for each integrator at 27k and 203k, with the
  error against the same resolution at Euler's chi = 1/16 (the removal front's time
  error alone) and against 1.6M; all in ``docs/results/accuracy_cost_laser.csv`` (the
  sweeps have ``sweep = 1``).
- ``report``: the Pareto plots (``docs/figures/accuracy_cost_*.png``) and the page.

Times are wall seconds on this 2-core machine, 2 ranks, one Numba thread each, warm JIT
cache (except the ``jit`` part). Memory is the bytes of the arrays summed over ranks,
not the process's resident size (which only grows within one study process).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import pathlib
import subprocess
import sys
import tempfile
import time

from psph.numerics.integrate import FIXED_STAGES
from psph.numerics.schemes import SCHEMES  # import psph starts no MPI: the driver may import it
from psph.studies.launch import mpi_env

ROOT = pathlib.Path(__file__).resolve().parent.parent
RESULTS = ROOT / "docs" / "results"
FIGURES = ROOT / "docs" / "figures"
PAGE = ROOT / "docs" / "accuracy-vs-cost.md"
QUICK = "--quick" in sys.argv  # a smoke test: small grids, everything into out/
if QUICK:
    RESULTS = FIGURES = ROOT / "out" / "accuracy_quick"
    PAGE = RESULTS / "accuracy-vs-cost.md"
KERNELS = ("cubic_spline", "wendland_quintic")
H_OVER_DX = (1.0, 1.25, 1.5)
DXS = (1.0, 0.5, 0.25)
ARRANGEMENTS = ("regular", "jittered")
GRID_STEPS = (("euler", 0.25), ("rk4", 0.25), ("rkc", 1.0))
PULSE_SWEEP = {"euler": (0.03125, 0.0625, 0.125, 0.25, 0.5),
               "rk4": (0.125, 0.25, 0.5, 1.0),
               "rkc": (0.25, 0.5, 1.0, 2.0, 4.0, 8.0)}
PULSE_SWEEP_CASES = (("FMFS", "wendland_quintic", 1.5, "jittered"),
                     ("BSH", "cubic_spline", 1.0, "regular"))
LASER_SWEEP = {"euler": (0.0625, 0.125, 0.25, 0.5),
               "rk4": (0.25, 0.5, 1.0),
               "rkc": (0.5, 1.0, 2.0, 4.0, 8.0)}
REFERENCE = "laser_1600k"
LASER_GRID = ("27k", "203k")
LASER_EXTRA = ("672k",)
SWEEP_DX = 0.25
if QUICK:
    SCHEMES, DXS, SWEEP_DX, REFERENCE = ("BSH", "FMFS"), (1.0,), 0.5, "laser_27k"
    LASER_GRID, LASER_EXTRA = ("27k",), ()
    PULSE_SWEEP = {k: v[:3] for k, v in PULSE_SWEEP.items()}
    LASER_SWEEP = {k: v[:2] for k, v in LASER_SWEEP.items()}

PULSE_FIELDS = ["scheme", "kernel", "h_over_dx", "dx", "arrangement", "integrator", "chi",
                "chi_stable", "stages", "particles", "steps", "L2", "Linf", "nnz", "blend",
                "boundary_rows_pse", "fallback", "time_lattice", "time_neighbors",
                "time_weights", "time_stability", "time_setup", "time_loop", "time_total",
                "memory_operator_mb", "memory_neighbors_mb"]
SWEEP_FIELDS = ["scheme", "kernel", "h_over_dx", "arrangement", "dx", "integrator", "chi",
                "stages", "steps", "L2", "time_error", "time_loop", "evaluations"]
LASER_FIELDS = ["resolution", "particles", "scheme", "kernel", "h_over_dx", "integrator",
                "chi", "stages", "steps", "removed_volume_pct", "penetration_depth_um",
                "full_penetration", "removed_error", "depth_error", "removed_error_time",
                "depth_error_time", "time_lattice", "time_neighbors", "time_weights",
                "time_setup", "time_loop", "time_total", "nnz", "memory_operator_mb",
                "relative_residual"]


# --- parts that run psph (each in its own mpirun; the driver only launches them) ---------
def jit_part(scheme):
    """Time the first and the second Gaussian-pulse run of ``scheme`` in this process."""
    t = time.perf_counter()
    from psph.cases.gaussian_pulse import GaussianPulse, run
    from psph.parallel import world

    imported = time.perf_counter() - t
    comm = world()
    cfg = GaussianPulse.of(scheme=scheme, dx=1.0)
    times = []
    for _ in range(2):
        t = time.perf_counter()
        run(cfg, comm)
        times.append(time.perf_counter() - t)
    print(json.dumps({"scheme": scheme, "import_s": imported, "first_s": times[0],
                      "second_s": times[1], "jit_s": times[0] - times[1]}))


def _pulse_row(r):
    st = r["stability"]
    return {**{k: r[k] for k in ("scheme", "kernel", "h_over_dx", "dx", "arrangement",
                                 "integrator", "particles", "steps", "L2", "Linf", "nnz",
                                 "blend", "boundary_rows_pse", "fallback", "time_lattice",
                                 "time_neighbors", "time_weights", "time_stability",
                                 "time_setup", "time_loop")},
            "chi": st["chi"], "chi_stable": st["chi_stable"], "stages": st["stages"] or "",
            "time_total": r["time_setup"] + r["time_loop"],
            "memory_operator_mb": r["memory_operator"] / 1e6,
            "memory_neighbors_mb": r["memory_neighbors"] / 1e6}


def pulse_part():
    import numpy as np

    from psph.cases.gaussian_pulse import GaussianPulse, run
    from psph.errors import UnstableStep
    from psph.parallel import world

    comm = world()
    for s in SCHEMES:  # warm the JIT: no point's time includes compilation
        run(GaussianPulse.of(scheme=s, dx=1.0), comm)
    rows = []
    configs = [(s, k, h, dx, a, i, c) for s in SCHEMES for k in KERNELS for h in H_OVER_DX
               for a in ARRANGEMENTS for dx in DXS for i, c in GRID_STEPS]
    start = time.perf_counter()
    for n, (s, k, h, dx, a, i, c) in enumerate(configs, 1):
        r = run(GaussianPulse.of(scheme=s, kernel=k, h_over_dx=h, dx=dx, arrangement=a,
                                 integrator=i, chi=c, auto_chi=True), comm)
        rows.append(_pulse_row(r))
        _progress(comm, n, len(configs), start, f"pulse {s} {k} h={h} {a} dx={dx} {i}")
    _write(comm, "accuracy_cost_pulse.csv", PULSE_FIELDS, rows)

    sweep = []
    for s, k, h, a in PULSE_SWEEP_CASES:
        base = GaussianPulse.of(scheme=s, kernel=k, h_over_dx=h, arrangement=a, dx=SWEEP_DX)
        ref = run(_replace(base, integrator="rk4", chi=0.01), comm, keep_field=True)
        for integrator, chis in PULSE_SWEEP.items():
            for chi in chis:
                try:
                    r = run(_replace(base, integrator=integrator, chi=chi), comm,
                            keep_field=True)
                except UnstableStep:
                    continue  # above the stability limit: not a point of the sweep
                # same layout on the same rank; over the updated particles
                d = (r["temperature"] - ref["temperature"])[~r["on_face"]]
                err = math.sqrt(comm.sum(float(np.dot(d, d))) / r["updated"])
                stages = r["stability"]["stages"] or FIXED_STAGES[integrator]
                sweep.append({"scheme": s, "kernel": k, "h_over_dx": h, "arrangement": a,
                              "dx": SWEEP_DX, "integrator": integrator, "chi": chi,
                              "stages": stages, "steps": r["steps"], "L2": r["L2"],
                              "time_error": err, "time_loop": r["time_loop"],
                              "evaluations": r["steps"] * stages})
                _progress(comm, len(sweep), None, start, f"sweep {s} {integrator} chi={chi}")
    _write(comm, "accuracy_cost_pulse_integrators.csv", SWEEP_FIELDS, sweep)


def _replace(cfg, **kw):
    return cfg.with_values(**kw)


def laser_part():
    import psph
    from psph.errors import SetupError
    from psph.parallel import world

    comm = world()

    def run(scene, **numerics):
        overrides = ['output.dir=""', *(f"numerics.{k}={v}" for k, v in numerics.items())]
        s = psph.run(psph.load(scene, overrides), comm)["summary"]
        t = s["time"]
        return {"resolution": scene.removeprefix("laser_"), "particles": s["particles"],
                "scheme": s["scheme"], "kernel": s["kernel"], "h_over_dx": s["h_over_dx"],
                "integrator": s["integrator"], "chi": s["stability"]["chi"],
                "stages": s["stability"]["stages"] or "", "steps": s["steps"],
                "removed_volume_pct": s["removed_volume_pct"],
                "penetration_depth_um": s["penetration_depth"] * 1e6,
                "full_penetration": int(s["full_penetration"]),
                "time_lattice": t["lattice"], "time_neighbors": t["neighbors"],
                "time_weights": t["weights"], "time_setup": t["setup"], "time_loop": t["loop"],
                "time_total": t["setup"] + t["loop"], "nnz": s["nnz"],
                "memory_operator_mb": (12 * s["nnz"] + 16 * s["particles"]) / 1e6,
                "relative_residual": s["energy"]["relative_residual"]}

    start = time.perf_counter()
    ref = run(REFERENCE)
    ref["resolution"] = "reference"
    _progress(comm, 1, None, start, f"reference {REFERENCE}")

    def against(row, base, prefix=""):
        row[f"removed_error{prefix}"] = abs(row["removed_volume_pct"] - base["removed_volume_pct"])
        row[f"depth_error{prefix}"] = abs(row["penetration_depth_um"] - base["penetration_depth_um"])
        return row

    rows = [against(dict(ref), ref)]
    configs = [(r, s, k, h) for r in LASER_GRID for s in SCHEMES for k in KERNELS
               for h in H_OVER_DX] + [(r, s, None, None) for r in LASER_EXTRA for s in SCHEMES]
    for n, (res, s, k, h) in enumerate(configs, 1):
        kw = {"scheme": s, "auto_chi": "true"}
        if k:
            kw.update(kernel=k, h_over_dx=h)
        rows.append(against(run(f"laser_{res}", **kw), ref))
        _progress(comm, n, len(configs), start, f"laser {res} {s} {k} h={h}")
    for res in LASER_GRID:
        fine = None
        for integrator, chis in LASER_SWEEP.items():
            for chi in chis:
                try:
                    row = against(run(f"laser_{res}", integrator=integrator, chi=chi), ref)
                except SetupError:
                    continue  # above the stability limit
                row["sweep"] = 1
                fine = fine or row  # Euler at the smallest chi comes first
                if (fine["integrator"], fine["chi"]) != ("euler", LASER_SWEEP["euler"][0]):
                    raise RuntimeError(f"the time-error reference of {res} must be Euler at "
                                       f"chi = {LASER_SWEEP['euler'][0]}; it did not run")
                rows.append(against(row, fine, "_time"))
                _progress(comm, len(rows), None, start, f"sweep {res} {integrator} chi={chi}")
    _write(comm, "accuracy_cost_laser.csv", LASER_FIELDS + ["sweep"],
           [{"sweep": 0, **r} for r in rows])


def _progress(comm, n, total, start, what):
    if comm.is_root:
        eta = "" if not total else f" ETA {(time.perf_counter() - start) / n * (total - n):4.0f} s"
        print(f"[{n}{'/' + str(total) if total else ''}] {what}{eta}", file=sys.stderr,
              flush=True)


def _write(comm, name, fields, rows):
    if comm.is_root:
        RESULTS.mkdir(parents=True, exist_ok=True)
        with open(RESULTS / name, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
            w.writeheader()
            w.writerows(rows)


# --- the driver ----------------------------------------------------------------------
def run_jit(env):
    rows = []
    with tempfile.TemporaryDirectory() as cache:
        for scheme in SCHEMES[-1:] if QUICK else SCHEMES:
            for kind in ("cold", "warm"):
                if kind == "cold":  # a fresh, empty cache for each scheme
                    for p in pathlib.Path(cache).iterdir():
                        subprocess.run(["rm", "-rf", str(p)], check=True)
                out = subprocess.run(
                    [sys.executable, __file__, "--part", "jit", "--scheme", scheme,
                     *(["--quick"] if QUICK else [])],
                    cwd=ROOT, env={**env, "NUMBA_CACHE_DIR": cache}, check=True,
                    capture_output=True, text=True).stdout
                r = json.loads(out.strip().splitlines()[-1])
                rows.append({"cache": kind, **r})
                print(f"jit {scheme} {kind}: {r['jit_s']:.1f} s", file=sys.stderr, flush=True)
    with open(RESULTS / "accuracy_cost_jit.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--parts", nargs="+", default=["jit", "pulse", "laser", "report"],
                   choices=["jit", "pulse", "laser", "report"])
    p.add_argument("--ranks", type=int, default=2)
    p.add_argument("--quick", action="store_true", help="a smoke test: small grids, into out/")
    p.add_argument("--part", help=argparse.SUPPRESS)  # internal: run one part here
    p.add_argument("--scheme", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.part == "jit":
        return jit_part(args.scheme)
    if args.part == "pulse":
        return pulse_part()
    if args.part == "laser":
        return laser_part()
    env = mpi_env()
    RESULTS.mkdir(parents=True, exist_ok=True)
    elapsed = {}
    for part in args.parts:
        t = time.perf_counter()
        if part == "jit":
            run_jit(env)
        elif part in ("pulse", "laser"):
            subprocess.run(["mpirun", "-n", str(args.ranks), sys.executable, __file__,
                            "--part", part, *(["--quick"] if QUICK else [])], cwd=ROOT,
                           env=env, check=True)
        else:
            from psph.studies.pages import accuracy, accuracy_plots  # the docs builder's

            PAGE.write_text(accuracy.page(RESULTS))
            accuracy_plots.figures(FIGURES, RESULTS)
            print(f"wrote {PAGE} and {FIGURES}/accuracy_cost_*.png", file=sys.stderr)
        elapsed[part] = time.perf_counter() - t
        print(f"{part}: {elapsed[part]:.0f} s", file=sys.stderr, flush=True)
    if set(elapsed) - {"report"}:
        times = RESULTS / "accuracy_cost_elapsed.json"
        old = json.loads(times.read_text()) if times.exists() else {}
        old.update({k: round(v, 1) for k, v in elapsed.items() if k != "report"})
        times.write_text(json.dumps(old, indent=1) + "\n")


if __name__ == "__main__":
    main()

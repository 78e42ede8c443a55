"""Whole-benchmark timing: the Gaussian pulse at dx = 0.25 (68,921 particles), FMFS,
Wendland, h = 1.5 dx, RK4, jittered, on N ranks with a warm JIT cache.

Times each run two ways: end to end (the ``mpirun`` process, start to exit) and the
time loop alone (as the run reports it). Prints medians over ``--repeats`` runs.

    source run/env.sh
    .venv/bin/python benchmarks/bench_pulse.py --ranks 2 --repeats 5

Appends its figures, with the machine's CPU model, to ``docs/results/bench_pulse.csv``.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

from psph.studies.launch import mpi_env
from psph.studies.results import append_rows, machine

ROOT = pathlib.Path(__file__).resolve().parent.parent
CSV = ROOT / "docs" / "results" / "bench_pulse.csv"
FIELDS = ["date", "cpu", "ranks", "repeats", "scheme", "kernel", "h_over_dx", "dx",
          "arrangement", "integrator", "particles", "steps", "L2", "wall_median", "wall_min",
          "wall_max", "setup_median", "stability_median", "loop_median", "extra"]


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--ranks", type=int, default=2)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("args", nargs="*", help="extra psph arguments, e.g. --scheme PSE")
    args = p.parse_args()
    env = mpi_env()
    walls, loops, setups, stability = [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        out = pathlib.Path(tmp) / "r.json"
        cmd = ["mpirun", "-n", str(args.ranks), sys.executable, "-m", "psph",
               "gaussian_pulse", "--json", str(out), *args.args]
        subprocess.run(cmd, cwd=ROOT, env=env, check=True, capture_output=True)  # warm the cache
        for _ in range(args.repeats):
            t = time.perf_counter()
            subprocess.run(cmd, cwd=ROOT, env=env, check=True, capture_output=True)
            walls.append(time.perf_counter() - t)
            r = json.loads(out.read_text())
            loops.append(r["time_loop"])
            setups.append(r["time_setup"])
            stability.append(r["time_stability"])
    print(f"Gaussian pulse {r['scheme']} {r['kernel']} h={r['h_over_dx']}dx dx={r['dx']} "
          f"{r['arrangement']} {r['integrator']}, {r['particles']} particles, {args.ranks} rank(s), "
          f"L2 {r['L2']:.4e}")
    print(f"  end to end: median {statistics.median(walls):.2f} s (min {min(walls):.2f}, "
          f"max {max(walls):.2f}) over {args.repeats} runs")
    print(f"  setup:      median {statistics.median(setups):.3f} s")
    print(f"  loop:       median {statistics.median(loops):.3f} s")
    med = statistics.median
    append_rows(CSV, FIELDS, [{
        **machine(), "ranks": args.ranks, "repeats": args.repeats,
        **{k: r[k] for k in ("scheme", "kernel", "h_over_dx", "dx", "arrangement",
                             "integrator", "particles", "steps", "L2")},
        "wall_median": round(med(walls), 3), "wall_min": round(min(walls), 3),
        "wall_max": round(max(walls), 3), "setup_median": round(med(setups), 3),
        "stability_median": round(med(stability), 3), "loop_median": round(med(loops), 4),
        "extra": " ".join(args.args)}])


if __name__ == "__main__":
    main()

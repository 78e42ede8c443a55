"""Append a finished run's scale figures to ``docs/results/scale_runs.csv``: particles,
steps, set-up and loop time, the time a step takes, and the peak memory (from the run
summary: every rank's peak resident set, Python processes included, and their sum).

    mpirun -n 2 .venv/bin/python -m psph drilling_12500k --set time.end=3.526e-6 \\
        --set output.checkpoint_every=0 --out out/drilling_12500k_200   # 200 steps
    .venv/bin/python benchmarks/record_run.py out/drilling_12500k_200 --scene drilling_12500k
    mpirun -n 2 .venv/bin/python -m psph drilling_12500k          # the whole run (hours)
    mpirun -n 2 .venv/bin/python -m psph --restart out/drilling_12500k   # after a stop
    .venv/bin/python benchmarks/record_run.py out/drilling_12500k --scene drilling_12500k
    mpirun -n 2 .venv/bin/python -m psph laser_1600k --out out/laser_1600k
    .venv/bin/python benchmarks/record_run.py out/laser_1600k --scene laser_1600k

A run continued with ``--restart`` counts the steps of its last job only (its summary's
times are that job's: the diagnostics' wall time starts again at a restart), and
``step_median_s`` is the median of the steps' own wall times, which pauses and a
loaded machine move less than the mean ``step_s``.

the docs builder (``python -m psph.studies.pages``) puts the figures in ``docs/performance.md``.
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np

from psph.studies.results import append_rows, job_walls, machine

CSV = Path(__file__).resolve().parent.parent / "docs" / "results" / "scale_runs.csv"
FIELDS = ["date", "cpu", "scene", "ranks", "particles", "steps", "setup_s", "loop_s",
          "step_s", "conduction_step_s", "peak_gb_per_rank", "peak_gb", "bytes_per_particle", "step_median_s"]


def last_job_steps(out_dir):
    """The wall times (s) of the steps of the run's last job, from its diagnostics."""
    last = job_walls(csv.DictReader(open(Path(out_dir) / "diagnostics.csv")))[-1]
    return np.diff(last, prepend=0.0)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("out_dir")
    p.add_argument("--scene", required=True)
    args = p.parse_args()
    s = json.loads((Path(args.out_dir) / "summary.json").read_text())
    t, m = s["time"], s["memory"]
    walls = last_job_steps(args.out_dir)
    steps = walls.size
    row = {**machine(), "scene": args.scene, "ranks": s["ranks"], "particles": s["particles"],
           "steps": steps, "setup_s": round(t["setup"], 2), "loop_s": round(t["loop"], 2),
           "step_s": round(t["loop"] / steps, 4),
           "conduction_step_s": round(t["per_effect"].get("conduction", float("nan"))
                                      / steps, 4),
           "step_median_s": round(float(np.median(walls)), 4),
           "peak_gb_per_rank": max(m["peak_rss_gb"]), "peak_gb": m["total_gb"],
           "bytes_per_particle": round(m["total_gb"] * 1e9 / s["particles"])}
    append_rows(CSV, FIELDS, [row])
    print(row)


if __name__ == "__main__":
    main()

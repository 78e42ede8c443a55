"""Append a finished run's scale figures to ``docs/results/scale_runs.csv``: particles,
steps, set-up and loop time, the time a step takes, and the peak memory (from the run
summary: every rank's peak resident set, Python processes included, and their sum).

    mpirun -n 2 .venv/bin/python -m psph drilling_12500k --set time.end=3.526e-6 \\
        --set output.checkpoint_every=0 --out out/drilling_12500k_200   # 200 steps
    .venv/bin/python run/record_run.py out/drilling_12500k_200 --scene drilling_12500k
    mpirun -n 2 .venv/bin/python -m psph laser_1600k --out out/laser_1600k
    .venv/bin/python run/record_run.py out/laser_1600k --scene laser_1600k

``run/performance_report.py`` puts the figures in ``docs/performance.md``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from results_io import append_rows, machine  # run/, this script's own folder

CSV = Path(__file__).resolve().parent.parent / "docs" / "results" / "scale_runs.csv"
FIELDS = ["date", "cpu", "scene", "ranks", "particles", "steps", "setup_s", "loop_s",
          "step_s", "conduction_step_s", "peak_gb_per_rank", "peak_gb", "bytes_per_particle"]


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("out_dir")
    p.add_argument("--scene", required=True)
    args = p.parse_args()
    s = json.loads((Path(args.out_dir) / "summary.json").read_text())
    t, m = s["time"], s["memory"]
    row = {**machine(), "scene": args.scene, "ranks": s["ranks"], "particles": s["particles"],
           "steps": s["steps"], "setup_s": round(t["setup"], 2), "loop_s": round(t["loop"], 2),
           "step_s": round(t["loop"] / s["steps"], 4),
           "conduction_step_s": round(t["per_effect"].get("conduction", float("nan"))
                                      / s["steps"], 4),
           "peak_gb_per_rank": max(m["peak_rss_gb"]), "peak_gb": m["total_gb"],
           "bytes_per_particle": round(m["total_gb"] * 1e9 / s["particles"])}
    append_rows(CSV, FIELDS, [row])
    print(row)


if __name__ == "__main__":
    main()

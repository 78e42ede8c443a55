"""The seed's 72-configuration laser-drilling study (section 4.2, tables 3 to 6).

6 schemes x 2 kernels x h/dx in {1, 1.25, 1.5} x {27k, 203k particles}, the scenes
``laser_27k`` and ``laser_203k`` (seed table 2, 150 us pulse), through the Python API.
chi = 0.25 as in the seed, lowered to the proven stability limit where the operator
needs it (``numerics.auto_chi``; the chi used is in the tables). Writes

- ``docs/results/laser_study.csv``: every configuration (removed volume, penetration,
  validity checks, energy residual, chi, steps, wall times, the seed's values);
- ``docs/results/laser_penetration.csv``: penetration depth against time, every run;
- ``docs/figures/laser_penetration.png``: depth against time for the six schemes at
  both resolutions (Wendland, h = 1.5 dx; like seed figure 7);
- ``docs/figures/laser_removed_volume.png``: removed volume per scheme (like figure 6);
- ``docs/laser-study.md``: tables laid out like seed tables 3 to 6, ours beside the seed's.

    source run/env.sh
    mpirun -n 2 .venv/bin/python studies/laser_study.py          # about 10 minutes
    mpirun -n 2 .venv/bin/python studies/laser_study.py --only 27k
"""

from __future__ import annotations

import argparse
import csv
import json
import pathlib
import sys
import time

import psph
from psph.parallel import world
from psph.numerics.schemes import SCHEMES
from psph.studies.validity import validity
from psph.studies.seed import SEED

ROOT = pathlib.Path(__file__).resolve().parent.parent
KERNELS = ("cubic_spline", "wendland_quintic")
H_OVER_DX = (1.0, 1.25, 1.5)
RESOLUTIONS = {"27k": "laser_27k", "203k": "laser_203k"}

FIELDS = ["resolution", "kernel", "scheme", "h_over_dx", "particles", "ranks", "chi",
          "chi_stable", "steps", "removed_volume_pct", "full_penetration", "penetration_time",
          "penetration_depth", "max_temperature", "min_temperature", "max_step_rise",
          "max_temperature_before_removal", "min_temperature_before_removal",
          "max_source_rise", "valid", "relative_residual", "fallback_rows", "pse_blend", "time_setup",
          "time_loop", "time_total", "seed_removed_volume_pct", "seed_full_penetration",
          "seed_runtime"]


def run_one(comm, resolution, kernel, scheme, h):
    scene = psph.load(RESOLUTIONS[resolution], [
        'output.dir=""', f"numerics.scheme={scheme}", f"numerics.kernel={kernel}",
        f"numerics.h_over_dx={h}", "numerics.auto_chi=true"])
    comm.barrier()
    start = time.perf_counter()
    result = psph.run(scene, comm)
    total = time.perf_counter() - start
    s = result["summary"]
    seed = SEED[(resolution, kernel)][scheme]
    k = H_OVER_DX.index(h)
    row = {
        "resolution": resolution, "kernel": kernel, "scheme": scheme, "h_over_dx": h,
        "particles": s["particles"], "ranks": s["ranks"], "chi": s["stability"]["chi"],
        "chi_stable": s["stability"]["chi_stable"], "steps": s["steps"],
        "removed_volume_pct": s["removed_volume_pct"],
        "full_penetration": int(s["full_penetration"]),
        "penetration_time": s["penetration_time"], "penetration_depth": s["penetration_depth"],
        "max_temperature": s["extremes"]["max_temperature"],
        "min_temperature": s["extremes"]["min_temperature"],
        "max_step_rise": s["extremes"]["max_step_rise"],
        **{k: s["extremes"][k] for k in ("max_temperature_before_removal",
                                         "min_temperature_before_removal", "max_source_rise")},
        "valid": int(validity(s, scene.config)),
        "relative_residual": s["energy"]["relative_residual"],
        "fallback_rows": s["fallback_rows"], "pse_blend": s["pse_blend"],
        "time_setup": s["time"]["setup"], "time_loop": s["time"]["loop"], "time_total": total,
        "seed_removed_volume_pct": seed[0][k], "seed_full_penetration": seed[1][k],
        "seed_runtime": seed[2][k],
    }
    depth = [(r["time"], r["penetration_depth"]) for r in result["series"]]
    return row, depth


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--only", choices=tuple(RESOLUTIONS), help="run one resolution")
    p.add_argument("--schemes", nargs="+", default=list(SCHEMES))
    args = p.parse_args()
    comm = world()
    resolutions = [args.only] if args.only else list(RESOLUTIONS)
    configs = [(r, k, s, h) for r in resolutions for k in KERNELS for s in args.schemes
               for h in H_OVER_DX]
    rows, depths = [], {}
    start = time.perf_counter()
    for n, config in enumerate(configs, 1):
        row, depth = run_one(comm, *config)
        rows.append(row)
        depths[config] = depth
        if comm.is_root:
            eta = (time.perf_counter() - start) / n * (len(configs) - n)
            print(f"[{n:2d}/{len(configs)}] {config[0]:4s} {config[1]:16s} {config[2]:5s} "
                  f"h={config[3]:<4}: removed {row['removed_volume_pct']:6.2f} %, full pen. "
                  f"{'yes' if row['full_penetration'] else 'no '}, valid {row['valid']}, "
                  f"{row['time_total']:5.1f} s; ETA {eta:4.0f} s", file=sys.stderr, flush=True)
    elapsed = time.perf_counter() - start
    if comm.is_root:
        write_outputs(rows, depths, elapsed, comm.size)


def write_outputs(rows, depths, elapsed, ranks):
    results = ROOT / "docs" / "results"
    figures = ROOT / "docs" / "figures"
    results.mkdir(parents=True, exist_ok=True)
    figures.mkdir(parents=True, exist_ok=True)
    with open(results / "laser_study.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        w.writerows(rows)
    with open(results / "laser_penetration.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["resolution", "kernel", "scheme", "h_over_dx", "time", "penetration_depth"])
        for (r, k, s, h), series in depths.items():
            for t, d in series:
                w.writerow([r, k, s, h, t, d])
    (results / "laser_study_elapsed.json").write_text(
        json.dumps({"elapsed_s": round(elapsed), "ranks": ranks}) + "\n")
    from psph.studies.pages import laser_study  # the docs builder's page and figures

    (ROOT / laser_study.PAGE).write_text(laser_study.page(results))
    laser_study.figures(figures, results)


if __name__ == "__main__":
    main()

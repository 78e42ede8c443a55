"""What the physics beyond the seed costs: the 203k run side by side (issue 12).

    source run/env.sh
    .venv/bin/python benchmarks/bench_physics.py [--repeats 3] [--ranks 2]   # about 4 minutes
    .venv/bin/python benchmarks/bench_physics.py --large                     # + 1.6M, 10 minutes

Each run is a whole ``mpirun -n RANKS python -m psph SCENE --out TMP`` command (after one
warm-up run that loads the JIT cache), the configurations alternating so that the
machine's drift falls on all of them alike; medians of ``--repeats``:

- ``seed coupling``: ``laser_203k`` with ``numerics.coupling = "rows"``, the default run
  as it was before the energy-exact coupling;
- ``default``: ``laser_203k`` as shipped (the pair coupling);
- ``every new effect``: ``drilling --dx 2.5e-6`` (SS 316L with latent heats, k(T) and
  c(T) through the enthalpy, vaporisation removal with the excess passed on, the pair
  coupling), and the same with melt removal.

``--large`` adds ``drilling`` at 1.6M particles (``--dx 1.25e-6 --h-over-dx 1.25``) once.
Appends to ``docs/results/bench_physics.csv`` with the CPU model.
"""

from __future__ import annotations

import argparse
import statistics

from bench_laser import run_once  # benchmarks/, this script's own folder
from psph.studies.results import append_rows, machine

from bench_laser import ROOT

CSV = ROOT / "docs" / "results" / "bench_physics.csv"
FIELDS = ["date", "cpu", "run", "scene", "args", "ranks", "repeats", "particles", "steps",
          "wall", "loop", "conduction", "removal", "labels", "refresh", "ratio_to_default",
          "removed_volume_pct", "penetration_depth_um", "relative_residual"]
RUNS = {
    "seed coupling": ("laser_203k", ["--set", "numerics.coupling=rows"]),
    "default": ("laser_203k", []),
    "every new effect (vaporisation)": ("drilling", ["--dx", "2.5e-6"]),
    "every new effect (melt)": ("drilling", ["--dx", "2.5e-6", "--set",
                                             "effects.removal.model=melt"]),
}
LARGE = {"1.6M every new effect (vaporisation)": ("drilling", ["--dx", "1.25e-6",
                                                               "--h-over-dx", "1.25"])}


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--ranks", type=int, default=2)
    p.add_argument("--large", action="store_true")
    args = p.parse_args()
    run_once("laser_27k", ["--set", "time.end=5e-6", "--set", "effects.laser.end=5e-6"],
             args.ranks)
    run_once("drilling", ["--set", "time.end=5e-6", "--set", "effects.laser.end=5e-6"],
             args.ranks)
    results = {name: [] for name in RUNS}
    for _ in range(args.repeats):
        for name, (scene, extra) in RUNS.items():
            results[name].append(run_once(scene, extra, args.ranks))
            print(name, results[name][-1]["time"]["loop"], flush=True)
    if args.large:
        for name, (scene, extra) in LARGE.items():
            results[name] = [run_once(scene, extra, args.ranks)]
    runs = {**RUNS, **(LARGE if args.large else {})}
    rows = []
    for name, (scene, extra) in runs.items():
        rs = results[name]
        med = lambda f: statistics.median(f(r) for r in rs)  # noqa: E731
        per = lambda k: round(med(lambda r: r["time"]["per_effect"].get(k, 0.0)), 3)  # noqa: E731
        last = rs[-1]
        rows.append({**machine(), "run": name, "scene": scene, "args": " ".join(extra),
                     "ranks": args.ranks, "repeats": len(rs), "particles": last["particles"],
                     "steps": last["steps"], "wall": round(med(lambda r: r["wall"]), 2),
                     "loop": round(med(lambda r: r["time"]["loop"]), 3),
                     "conduction": per("conduction"), "removal": per("removal"),
                     "labels": per("labels"), "refresh": per("refresh"),
                     "removed_volume_pct": round(last["removed_volume_pct"], 3),
                     "penetration_depth_um": round(last["penetration_depth"] * 1e6, 3),
                     "relative_residual": last["energy"]["relative_residual"]})
    default = next(r for r in rows if r["run"] == "default")["wall"]
    for r in rows:
        r["ratio_to_default"] = round(r["wall"] / default, 3)
        print(f"{r['run']}: wall {r['wall']} s (x{r['ratio_to_default']} the default), loop "
              f"{r['loop']} s, residual {r['relative_residual']:.2e}", flush=True)
    append_rows(CSV, FIELDS, rows)


if __name__ == "__main__":
    main()

"""Runtime of the six schemes at 27k, 203k and 1.6M particles (like seed figure 9).

Every scheme inside (PSE on the surfaces), Wendland quintic, h = 1.25 dx (the 1.6M
scene's smoothing length, used at all three resolutions), Euler, chi = 0.25 lowered to
the proven stability limit where the operator needs it (``numerics.auto_chi``), all
effects, 150 us; each run is a whole ``mpirun -n RANKS python -m psph SCENE`` command
with no output files, timed from start to exit. Writes

- ``docs/results/scheme_runtimes.csv``: wall, setup and loop time, steps and chi of
  every run, with the seed's runtime where its tables give one (27k and 203k, tables
  4 and 6; its 1.6M runtimes are only drawn in its figure 9, not printed);
- ``docs/figures/scheme_runtimes.png``: runtime against particles, linear and log-log,
  ours (solid) beside the seed's (dashed);

and prints a markdown table. Runs already in the CSV are kept unless ``--again``:

    source run/env.sh
    .venv/bin/python benchmarks/bench_schemes.py                  # about 20 minutes
    .venv/bin/python benchmarks/bench_schemes.py --only 27k 203k  # about 2 minutes
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
from psph.studies.launch import mpi_env
from psph.studies.results import machine
from psph.studies.seed import SEED

from psph.numerics.schemes import SCHEMES  # noqa: E402 - import psph starts no MPI

RESOLUTIONS = {"27k": "laser_27k", "203k": "laser_203k", "1.6M": "laser_1600k"}
H_OVER_DX = 1.25
KERNEL = "wendland_quintic"
CSV = ROOT / "docs" / "results" / "scheme_runtimes.csv"
FIGURE = ROOT / "docs" / "figures" / "scheme_runtimes.png"
FIELDS = ["date", "cpu", "resolution", "scheme", "particles", "ranks", "steps", "chi", "wall",
          "setup", "loop", "removed_volume_pct", "seed_runtime"]


def seed_runtime(resolution, scheme):
    table = SEED.get((resolution, KERNEL))
    return "" if table is None else table[scheme][2][1]  # the h = 1.25 dx column


def run_one(resolution, scheme, ranks):
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "summary.json"
        cmd = ["mpirun", "-n", str(ranks), sys.executable, "-m", "psph",
               RESOLUTIONS[resolution], "--scheme", scheme, "--kernel", KERNEL,
               "--h-over-dx", str(H_OVER_DX), "--set", "numerics.auto_chi=true",
               "--set", 'output.dir=""', "--json", str(out)]
        t0 = time.perf_counter()
        subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True,
                       env=mpi_env())
        wall = time.perf_counter() - t0
        s = json.loads(out.read_text())
    return {**machine(), "resolution": resolution, "scheme": scheme,
            "particles": s["particles"],
            "ranks": ranks, "steps": s["steps"], "chi": s["stability"]["chi"],
            "wall": round(wall, 2), "setup": round(s["time"]["setup"], 2),
            "loop": round(s["time"]["loop"], 2),
            "removed_volume_pct": round(s["removed_volume_pct"], 2),
            "seed_runtime": seed_runtime(resolution, scheme)}


def read_rows():
    if not CSV.exists():
        return {}
    with CSV.open() as f:
        return {(r["resolution"], r["scheme"]): r for r in csv.DictReader(f)}


def write_rows(rows):
    CSV.parent.mkdir(parents=True, exist_ok=True)
    order = [(res, s) for res in RESOLUTIONS for s in SCHEMES]
    with CSV.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        for key in order:
            if key in rows:
                w.writerow({k: rows[key].get(k, "") for k in FIELDS})


def plot(rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4))
    colours = dict(zip(SCHEMES, plt.rcParams["axes.prop_cycle"].by_key()["color"]))
    by_scheme = {s: sorted((r for r in rows.values() if r["scheme"] == s),
                           key=lambda r: int(r["particles"])) for s in SCHEMES}
    for ax, with_seed in ((axes[0], False), (axes[1], True)):
        for scheme, ours in by_scheme.items():
            c = colours[scheme]
            ax.plot([int(r["particles"]) for r in ours], [float(r["wall"]) for r in ours],
                    "o-", color=c, label=f"{scheme} (psph)")
            seed = [r for r in ours if r["seed_runtime"] not in ("", None)]
            if with_seed:
                ax.plot([int(r["particles"]) for r in seed],
                        [float(r["seed_runtime"]) for r in seed], "s--", color=c, alpha=0.6,
                        label=f"{scheme} (seed)")
        ax.set_xlabel("particles")
        ax.set_ylabel("runtime (s)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_title("psph, linear")
    axes[1].set_xscale("log")
    axes[1].set_yscale("log")
    axes[1].set_title("psph (solid) and the seed (dashed), log-log")
    axes[1].legend(fontsize=7, ncol=2)
    width = 0.8 / len(RESOLUTIONS)
    for k, res in enumerate(RESOLUTIONS):
        got = [rows.get((res, s)) for s in SCHEMES]
        axes[2].bar([i + k * width for i in range(len(SCHEMES))],
                    [float(r["setup"]) if r else 0.0 for r in got], width, label=res)
    axes[2].set_xticks([i + width for i in range(len(SCHEMES))], SCHEMES)
    axes[2].set_yscale("log")
    axes[2].set_ylabel("set-up: lattice, neighbours, weights, effects (s)")
    axes[2].set_title("psph set-up, where the schemes differ")
    axes[2].legend(fontsize=8)
    fig.suptitle(f"Laser case, {KERNEL}, h = {H_OVER_DX} dx, 150 us; psph on 2 ranks "
                 "(whole command), the seed serial (its tables 4 and 6)", fontsize=9)
    fig.tight_layout()
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGURE, dpi=120)


def table(rows):
    lines = ["| scheme | " + " | ".join(f"{res} psph: wall (setup + loop) | {res} seed"
                                        for res in RESOLUTIONS)
             + " |", "|---" * (1 + 2 * len(RESOLUTIONS)) + "|"]
    for scheme in SCHEMES:
        cells = []
        for res in RESOLUTIONS:
            r = rows.get((res, scheme))
            cells.append(f"{float(r['wall']):.1f} s ({float(r['setup']):.1f} + "
                         f"{float(r['loop']):.1f})" if r else "")
            cells.append(f"{r['seed_runtime']} s" if r and r["seed_runtime"] != "" else "-")
        lines.append(f"| {scheme} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--only", nargs="+", choices=list(RESOLUTIONS), default=list(RESOLUTIONS))
    p.add_argument("--schemes", nargs="+", choices=list(SCHEMES), default=list(SCHEMES))
    p.add_argument("--ranks", type=int, default=2)
    p.add_argument("--again", action="store_true", help="rerun runs already in the CSV")
    args = p.parse_args()
    rows = read_rows()
    for res in args.only:
        for scheme in args.schemes:
            if (res, scheme) in rows and not args.again:
                continue
            rows[(res, scheme)] = run_one(res, scheme, args.ranks)
            r = rows[(res, scheme)]
            print(f"{res} {scheme}: {r['wall']} s (setup {r['setup']}, loop {r['loop']}, "
                  f"{r['steps']} steps, chi {r['chi']})", flush=True)
            write_rows(rows)
    plot(rows)
    print(table(rows))


if __name__ == "__main__":
    main()

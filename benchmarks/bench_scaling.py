"""Strong scaling of the laser case: the same scene on 1, 2, 3 and 4 ranks.

    source run/env.sh
    .venv/bin/python benchmarks/bench_scaling.py [--scene laser_203k] [--ranks 1 2 3 4] [--repeats 3]

Runs ``mpirun -n N python -m psph SCENE --json`` for each rank count (3 and 4 are
oversubscribed on this 2-core machine) and prints the median setup and loop times, the
loop speedup over 1 rank, and the per-effect loop times; appends them, with the
machine's CPU model, to ``docs/results/bench_scaling.csv``.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from psph.studies.launch import mpi_env
from psph.studies.results import append_rows, machine

ROOT = Path(__file__).resolve().parent.parent
CSV = ROOT / "docs" / "results" / "bench_scaling.csv"
FIELDS = ["date", "cpu", "scene", "ranks", "cores", "repeats", "setup", "loop", "speedup",
          "conduction", "removal", "refresh", "halo", "reductions", "extra"]


def run_once(scene, ranks, extra):
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "s.json"
        cmd = ["mpirun", "-n", str(ranks), sys.executable, "-m", "psph", scene,
               "--set", 'output.dir=""', "--json", str(out), *extra]
        subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True,
                       env=mpi_env())
        return json.loads(out.read_text())


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--scene", default="laser_203k")
    p.add_argument("--ranks", nargs="+", type=int, default=[1, 2, 3, 4])
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--set", action="append", default=[])
    args = p.parse_args()
    extra = [x for item in args.set for x in ("--set", item)]
    cores = os.cpu_count()
    base = None
    print(f"{args.scene}: median of {args.repeats} runs per rank count ({cores} cores)")
    print("| ranks | setup (s) | loop (s) | loop speedup | conduction (s) | removal (s) | "
          "refresh (s) | note |")
    print("|---|---|---|---|---|---|---|---|")
    for ranks in args.ranks:
        runs = [run_once(args.scene, ranks, extra) for _ in range(args.repeats)]
        med = lambda f: statistics.median(f(r) for r in runs)  # noqa: E731
        loop = med(lambda r: r["time"]["loop"])
        base = loop if base is None else base
        per = lambda k: med(lambda r: r["time"]["per_effect"].get(k, 0.0))  # noqa: E731
        note = "oversubscribed" if ranks > cores else ""
        print(f"| {ranks} | {med(lambda r: r['time']['setup']):.2f} | {loop:.2f} | "
              f"{base / loop:.2f} | {per('conduction'):.2f} | {per('removal'):.2f} | "
              f"{per('refresh'):.2f} | {note} |", flush=True)
        comm = lambda k: med(lambda r: r["time"]["communication"].get(k, 0.0))  # noqa: E731
        append_rows(CSV, FIELDS, [{
            **machine(), "scene": args.scene, "ranks": ranks, "cores": cores,
            "repeats": args.repeats, "setup": round(med(lambda r: r["time"]["setup"]), 3),
            "loop": round(loop, 3), "speedup": round(base / loop, 3),
            "conduction": round(per("conduction"), 3), "removal": round(per("removal"), 3),
            "refresh": round(per("refresh"), 3), "halo": round(comm("halo"), 3),
            "reductions": round(comm("reductions"), 3), "extra": " ".join(args.set)}])


if __name__ == "__main__":
    main()

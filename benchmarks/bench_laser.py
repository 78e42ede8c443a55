"""The laser case's time, memory and output at 27k, 203k, 672k and 1.6M particles.

    source run/env.sh
    .venv/bin/python benchmarks/bench_laser.py [--quick] [--ranks 2]     # about 6 minutes

Each run is a whole ``mpirun -n RANKS python -m psph SCENE --out TMP`` command, timed
from start to exit, after one warm-up run that loads the JIT cache; its summary gives
the set-up, loop and per-effect times, the time in halo exchanges and collectives, and
every rank's peak memory; the output directory's size is measured. The runs:

- ``laser_27k`` and ``laser_203k`` (the default FMFS inside, PSE on the surfaces), three
  times each (medians);
- ``laser_672k`` with PSE and a snapshot every 25 us (the 672k pictures in the README);
- ``laser_1600k`` with a snapshot at 150 us, and its ``--check`` alone (the set-up).

``--quick``: 27k and 203k once. Appends every run, with the machine's CPU model, to
``docs/results/bench_laser.csv`` (the docs builder (``python -m psph.studies.pages``) puts it in
``docs/performance.md``).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from psph.studies.launch import mpi_env
from psph.studies.results import append_rows, machine

ROOT = Path(__file__).resolve().parent.parent
CSV = ROOT / "docs" / "results" / "bench_laser.csv"
FIELDS = ["date", "cpu", "run", "scene", "args", "ranks", "repeats", "particles", "steps",
          "wall", "setup", "neighbors", "weights", "stability", "loop", "conduction",
          "removal", "refresh", "laser", "losses", "halo", "reductions", "peak_gb_total",
          "peak_gb_max_rank", "output_mb", "snapshots", "removed_volume_pct",
          "penetration_depth_um", "template_rows", "chi", "chi_stable"]
RUNS = {  # name -> (scene, extra arguments, repeats)
    "27k": ("laser_27k", [], 3),
    "203k": ("laser_203k", [], 3),
    "672k PSE with snapshots": ("laser_672k", ["--scheme", "PSE", "--set",
                                               "output.interval=25e-6"], 1),
    "1.6M with snapshots": ("laser_1600k", ["--set", "output.interval=150e-6"], 1),
    "1.6M set-up (--check)": ("laser_1600k", ["--check"], 1),
}
ENV = mpi_env()


def size_mb(path: Path) -> float:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file()) / 1e6


def run_once(scene, extra, ranks):
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "o"
        cmd = ["mpirun", "-n", str(ranks), sys.executable, "-m", "psph", scene, *extra]
        if "--check" not in extra:
            cmd += ["--out", str(out)]
        t0 = time.perf_counter()
        subprocess.run(cmd, cwd=ROOT, env=ENV, check=True, capture_output=True)
        wall = time.perf_counter() - t0
        if "--check" in extra:
            return {"wall": wall}
        s = json.loads((out / "summary.json").read_text())
        s["wall"] = wall
        s["output_mb"] = size_mb(out)
        s["snapshots"] = len(list((out / "fields").glob("step_*.h5")))
        return s


def row(name, scene, extra, ranks, runs):
    med = lambda f: statistics.median(f(r) for r in runs)  # noqa: E731
    out = {**machine(), "run": name, "scene": scene, "args": " ".join(extra), "ranks": ranks,
           "repeats": len(runs), "wall": round(med(lambda r: r["wall"]), 2)}
    if "time" not in runs[0]:  # --check: the wall time is the set-up
        return out
    t = lambda k: round(med(lambda r: r["time"][k]), 3)  # noqa: E731
    per = lambda k: round(med(lambda r: r["time"]["per_effect"].get(k, 0.0)), 3)  # noqa: E731
    comm = lambda k: round(med(lambda r: r["time"]["communication"].get(k, 0.0)), 3)  # noqa: E731
    last = runs[-1]
    out.update({
        "particles": last["particles"], "steps": last["steps"], "setup": t("setup"),
        "neighbors": t("neighbors"), "weights": t("weights"), "stability": t("stability"),
        "loop": t("loop"), "conduction": per("conduction"), "removal": per("removal"),
        "refresh": per("refresh"), "laser": per("laser"),
        "losses": round(per("convection") + per("radiation"), 3), "halo": comm("halo"),
        "reductions": comm("reductions"),
        "peak_gb_total": round(med(lambda r: r["memory"]["total_gb"]), 3),
        "peak_gb_max_rank": round(med(lambda r: max(r["memory"]["peak_rss_gb"])), 3),
        "output_mb": round(med(lambda r: r["output_mb"]), 1), "snapshots": last["snapshots"],
        "removed_volume_pct": round(last["removed_volume_pct"], 3),
        "penetration_depth_um": round(last["penetration_depth"] * 1e6, 3),
        "template_rows": last["template_rows"], "chi": last["stability"]["chi"],
        "chi_stable": round(last["stability"]["chi_stable"], 4),
    })
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="27k and 203k, once each")
    p.add_argument("--ranks", type=int, default=2)
    args = p.parse_args()
    runs = {k: v for k, v in RUNS.items() if not args.quick or k in ("27k", "203k")}
    run_once("laser_27k", ["--set", "time.end=5e-6", "--set", "effects.laser.end=5e-6"],
             args.ranks)  # warm the JIT cache
    rows = []
    for name, (scene, extra, repeats) in runs.items():
        results = [run_once(scene, extra, args.ranks) for _ in range(1 if args.quick else repeats)]
        rows.append(row(name, scene, extra, args.ranks, results))
        r = rows[-1]
        print(f"{name}: wall {r['wall']} s" + (
            f", setup {r['setup']} s, loop {r['loop']} s (conduction {r['conduction']}), "
            f"peak {r['peak_gb_total']} GB, output {r['output_mb']} MB" if "loop" in r else ""),
            flush=True)
    append_rows(CSV, FIELDS, rows)


if __name__ == "__main__":
    main()

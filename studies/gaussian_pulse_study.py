"""The Gaussian-pulse sweep (seed section 4.1, figure 4), through the Python API.

6 schemes x 2 kernels x h/dx in {1, 1.25, 1.5} x {regular, jittered} x dx in
{1, 0.5, 0.25}, RK4, chi = 0.25 (lowered to the stability limit of the operator where
it needs it: ``auto_chi``; the chi used is in the CSV). Writes

- ``docs/results/gaussian_pulse.csv``: every point (errors, steps, fallbacks, times);
- ``docs/figures/gaussian_pulse_<arrangement>.png``: L2 error against dx, log-log, one
  panel per kernel and h/dx (the seed's figure 4 is the cubic-spline, h = 1.5 dx panel);
- ``docs/gaussian-pulse.md``: observed orders and wall times.

    source run/env.sh
    mpirun -n 2 .venv/bin/python studies/gaussian_pulse_study.py    # about 3 minutes
"""

from __future__ import annotations

import argparse
import csv
import json
import pathlib
import os
import sys
import time

from psph.cases.gaussian_pulse import GaussianPulse, run
from psph.numerics.kernels import KERNELS
from psph.parallel import world
from psph.numerics.schemes import SCHEMES

ROOT = pathlib.Path(__file__).resolve().parent.parent
H_OVER_DX = (1.0, 1.25, 1.5)
ARRANGEMENTS = ("regular", "jittered")
DXS = (1.0, 0.5, 0.25)
FIELDS = ["scheme", "kernel", "h_over_dx", "arrangement", "dx", "particles", "chi", "steps", "L2",
          "Linf", "fallback", "nnz", "ranks", "time_neighbors", "time_weights", "time_setup",
          "time_loop"]


def sweep(comm, schemes, progress):
    rows = []
    total = len(schemes) * len(KERNELS) * len(H_OVER_DX) * len(ARRANGEMENTS) * len(DXS)
    start = time.perf_counter()
    for scheme in schemes:
        for kernel in KERNELS:
            for h in H_OVER_DX:
                for arrangement in ARRANGEMENTS:
                    for dx in DXS:
                        r = run(GaussianPulse.of(scheme=scheme, kernel=kernel, h_over_dx=h,
                                                 arrangement=arrangement, dx=dx, auto_chi=True),
                                comm)
                        r["chi"] = r["stability"]["chi"]
                        rows.append({k: r[k] for k in FIELDS})
                        if progress and comm.is_root:
                            n = len(rows)
                            eta = (time.perf_counter() - start) / n * (total - n)
                            print(f"\r[{n:3d}/{total}] {scheme:5s} {kernel:16s} h={h:<4} "
                                  f"{arrangement:8s} dx={dx:<4} L2={r['L2']:.3e}  "
                                  f"ETA {eta:4.0f} s", end="", file=sys.stderr, flush=True)
    if progress and comm.is_root:
        print(file=sys.stderr)
    return rows


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--schemes", default=",".join(SCHEMES))
    p.add_argument("--out", default=str(ROOT / "docs"))
    p.add_argument("--quiet", action="store_true")
    args = p.parse_args()
    comm = world()
    schemes = [s.strip().upper() for s in args.schemes.split(",")]
    # warm the JIT once so that no point's time includes compilation
    for s in schemes:
        run(GaussianPulse.of(scheme=s, dx=1.0), comm)
    rows = sweep(comm, schemes, not args.quiet)
    if not comm.is_root:
        return
    out = pathlib.Path(args.out)
    (out / "results").mkdir(parents=True, exist_ok=True)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    with open(out / "results" / "gaussian_pulse.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=FIELDS)
        writer.writeheader()
        writer.writerows(rows)
    (out / "results" / "gaussian_pulse_machine.json").write_text(
        json.dumps({"cores": os.cpu_count()}) + "\n")
    from psph.studies.pages import gaussian_pulse  # the docs builder's page and figures

    gaussian_pulse.figures(out / "figures", out / "results")
    (out / "gaussian-pulse.md").write_text(gaussian_pulse.page(out / "results"))
    print(f"wrote {out / 'gaussian-pulse.md'}, {out / 'results' / 'gaussian_pulse.csv'} and plots")


if __name__ == "__main__":
    main()

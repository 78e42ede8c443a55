"""What the energy-exact coupling of row schemes changes (issue 12, section 1).

    source run/env.sh
    mpirun -n 2 .venv/bin/python studies/coupling_study.py            # about 25 minutes
    mpirun -n 2 .venv/bin/python studies/coupling_study.py --parts spot   # 5 minutes

1. **Energy** (``--parts energy``): the drilling scenes at 27k, 203k and 1.6M particles
   (PSE on the surface rows, removal on), with FMFS inside (the default; the pair
   coupling) and with RKPM inside (the averaged conductances), each with
   ``numerics.coupling = "auto"`` (the default) and with each row's own weights
   (``"rows"``, the seed's): the ledger's relative residual, the removed volume and the
   loop time. ``--sizes 27k,203k`` leaves out the 1.6M runs; ``--schemes RKPM`` runs
   one scheme and keeps the CSV's rows of the other.
2. **Surface temperature** (``--parts spot``): the seed's Gaussian flux on the intact
   face of a 120 x 120 x 60 um block, removal and losses off, at dx = 5, 2.5 and 1.25 um
   to 20 us, against the semi-infinite closed form (``physics-next.md`` section 4): the
   peak temperature's error and its observed order, for both couplings, with FMFS inside
   (the pairs) and with RKPM inside (the averaged conductances).

Writes ``docs/results/coupling_energy.csv`` and ``docs/results/coupling_spot.csv``
(overwritten: they are results, not a benchmark history); the docs builder (``python -m psph.studies.pages``)
makes the page.
"""

from __future__ import annotations

import argparse
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]

from psph.studies.convergence import observed_order
from psph.studies.results import machine, read_csv, write_rows

SIZES = {"27k": "laser_27k", "203k": "laser_203k", "1600k": "laser_1600k"}
COUPLINGS = ("auto", "rows")
SPOT_DX = (5e-6, 2.5e-6, 1.25e-6)
SPOT_SCHEMES = ("FMFS", "RKPM")  # the default pairs, and the averaged conductances
ENERGY_SCHEMES = ("FMFS", "RKPM")  # the default (pairs) and a corrected one (average)
ENERGY_FIELDS = ("scheme", "size", "coupling", "resolved", "particles", "relative_residual",
                 "removed_volume_pct", "penetration_depth_um", "loop_s", "date", "cpu")
SPOT_FIELDS = ("scheme", "coupling", "resolved", "dx_um", "particles", "steps", "rise_K", "exact_K",
               "error", "order", "relative_residual", "loop_s")


def energy(comm, sizes, schemes) -> list[dict]:
    import psph
    from psph.cases import run as run_case

    rows = []
    for scheme, size, coupling in ((a, b, c) for a in schemes for b in sizes for c in COUPLINGS):
        cfg = psph.load(SIZES[size], ['output.dir=""', f"numerics.coupling={coupling}",
                                      f"numerics.scheme={scheme}"]).config
        s = run_case(cfg, comm)["summary"]
        rows.append({"scheme": scheme, "size": size, "coupling": coupling,
                     "resolved": s["coupling"], "particles": s["particles"],
                     "relative_residual": s["energy"]["relative_residual"],
                     "removed_volume_pct": s["removed_volume_pct"],
                     "penetration_depth_um": 1e6 * s["penetration_depth"],
                     "loop_s": s["time"]["loop"], **machine()})
        if comm.is_root:
            print(rows[-1], flush=True)
    return rows


def spot(comm) -> list[dict]:
    from psph.studies.verification import gaussian_spot

    rows = []
    for scheme, coupling in ((s, c) for s in SPOT_SCHEMES for c in COUPLINGS):
        previous = None
        for dx in SPOT_DX:
            r = gaussian_spot(comm, dx, 20e-6, f"numerics.coupling={coupling}",
                              f"numerics.scheme={scheme}")
            order = (observed_order([2 * dx, dx], [previous, r["error"]], limit=0)
                     if previous else None)
            previous = r["error"]
            rows.append({"scheme": scheme, "coupling": coupling, "resolved": r["coupling"],
                         "dx_um": dx * 1e6,
                         "particles": r["particles"], "steps": r["steps"],
                         "rise_K": r["rise"], "exact_K": r["exact"], "error": r["error"],
                         "order": order, "relative_residual": r["relative_residual"],
                         "loop_s": r["loop_time"]})
            if comm.is_root:
                print(rows[-1], flush=True)
    return rows


def main():
    from psph.parallel import world

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parts", default="energy,spot")
    parser.add_argument("--sizes", default="27k,203k,1600k")
    parser.add_argument("--schemes", default=",".join(ENERGY_SCHEMES),
                        help="interior schemes of the energy part (the CSV keeps the rows of "
                        "the others)")
    args = parser.parse_args()
    comm = world()
    parts = args.parts.split(",")
    results = ROOT / "docs" / "results"
    if "spot" in parts:
        rows = spot(comm)
        if comm.is_root:
            write_rows(results / "coupling_spot.csv", SPOT_FIELDS, rows)
    if "energy" in parts:
        schemes = args.schemes.split(",")
        rows = energy(comm, args.sizes.split(","), schemes)
        path = results / "coupling_energy.csv"
        if comm.is_root:
            kept = [r for r in read_csv(path) if r.get("scheme", "FMFS") not in schemes] if (
                path.exists()) else []
            write_rows(path, ENERGY_FIELDS, [{"scheme": "FMFS", **r} for r in kept] + rows)


if __name__ == "__main__":
    main()

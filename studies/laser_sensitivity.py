"""How much the open modelling choices move the laser-drilling answer.

Starting from the shipped laser scenes (the seed's literal reading, FMFS inside, PSE on
the surfaces, Wendland, h = 1.5 dx), change one choice at a time, then a few
combinations, at 27k and 203k particles. Writes ``docs/results/laser_sensitivity.csv``
and, through the docs builder (:mod:`psph.studies.pages.sensitivity`), ``docs/laser-sensitivity.md``.

    source run/env.sh
    mpirun -n 2 .venv/bin/python studies/laser_sensitivity.py        # about 6 minutes
"""

from __future__ import annotations

import argparse
import csv
import pathlib
import sys
import time

import psph
from psph.parallel import world

ROOT = pathlib.Path(__file__).resolve().parent.parent
RESOLUTIONS = {"27k": "laser_27k", "203k": "laser_203k"}

VARIANTS = [
    ("shipped defaults (seed as printed)", []),
    ("flux normalised (integrates to a_L P_L)", ["effects.laser.profile=normalised"]),
    ("no n_z factor (flux per projected area)", ["effects.laser.normal_factor=none"]),
    ("every surface particle absorbs (no shadowing)", ["effects.laser.absorbers=all_surface"]),
    ("normals from the labels (seed eqs. 22-24 literally)", ["effects.laser.normals=labels"]),
    ("candidates: the whole kernel support", ["effects.removal.candidates=support"]),
    ("one-sided walls, full volumes (no images)",
     ["numerics.walls=one_sided", "numerics.volumes=full"]),
    ("truncated rows keep the interior scheme", ["numerics.truncated_rows=scheme"]),
    ("PSE everywhere", ["numerics.scheme=PSE"]),
    ("h = 1.0 dx", ["numerics.h_over_dx=1.0", "numerics.auto_chi=true"]),
    ("chi = 0.1 (smaller dt)", ["numerics.chi=0.1"]),
    ("RK4 instead of Euler", ["numerics.integrator=rk4"]),
    ("normalised flux and no n_z factor",
     ["effects.laser.profile=normalised", "effects.laser.normal_factor=none"]),
    ("normalised flux, no n_z factor, no shadowing",
     ["effects.laser.profile=normalised", "effects.laser.normal_factor=none",
      "effects.laser.absorbers=all_surface"]),
]


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--only", choices=tuple(RESOLUTIONS))
    args = p.parse_args()
    comm = world()
    resolutions = [args.only] if args.only else list(RESOLUTIONS)
    rows = []
    start = time.perf_counter()
    for label, overrides in VARIANTS:
        row = {"variant": label, "overrides": " ".join(overrides)}
        for res in resolutions:
            scene = psph.load(RESOLUTIONS[res], ['output.dir=""', *overrides])
            s = psph.run(scene, comm)["summary"]
            row[f"removed_{res}"] = s["removed_volume_pct"]
            row[f"full_penetration_{res}"] = int(s["full_penetration"])
            row[f"penetration_time_{res}"] = s["penetration_time"]
            row[f"depth_{res}"] = s["penetration_depth"]
            row[f"absorbed_{res}"] = s["energy"]["absorbed"]
        rows.append(row)
        if comm.is_root:
            print(f"{label:55s} " + "  ".join(f"{res}: {row[f'removed_{res}']:6.2f} %"
                                              for res in resolutions), file=sys.stderr)
    if comm.is_root:
        write(rows, time.perf_counter() - start)


def write(rows, elapsed):
    """The CSV and the time it took; the docs builder's page from them."""
    import json

    from psph.studies.pages import sensitivity

    results = ROOT / "docs" / "results"
    results.mkdir(parents=True, exist_ok=True)
    with open(results / "laser_sensitivity.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    (results / "laser_sensitivity_elapsed.json").write_text(
        json.dumps({"elapsed_s": round(elapsed)}) + "\n")
    (ROOT / sensitivity.PAGE).write_text(sensitivity.page(results))


if __name__ == "__main__":
    main()

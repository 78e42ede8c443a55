"""The laser model's verification cases, for ``docs/laser-verification.md``.

    source run/env.sh
    .venv/bin/python studies/laser_verification.py          # about 2 minutes

Flat plate against erfc (three resolutions, mirror walls and the seed-like one-sided
walls), absorbed power on a flat face, losses of a hot box, normals of a flat face and
of a cone-shaped hole, and the energy residual of the 27k laser case for conservative
and mixed scheme pairs. Writes ``docs/results/laser_verification.json``; the docs builder
(:mod:`psph.studies.pages.laser_verification`) makes the page from it, and
``docs/laser-model.md`` takes its figures from it too.
"""

from __future__ import annotations

import json

import numpy as np

from psph.cases import run as run_case
from psph.parallel import world
from psph.studies import verification
from psph.studies.pages import laser_verification as page
from psph.studies.results import CHECKOUT, RESULTS
from psph.studies.verification import config, only

WALLS = ((page.WALLS[0], ()),
         (page.WALLS[1], ("numerics.walls=one_sided", "numerics.volumes=full")))
PAIRS = (("BSH", "BSH"), ("PSE", "PSE"), ("FMFS", "PSE"), ("FMFS", "BSH"), ("BSH", "PSE"),
         ("PSE", "BSH"), ("CSPM", "PSE"), ("RKPM", "PSE"))


def flat_plates(comm) -> list[dict]:
    rows = []
    for label, extra in WALLS:
        for dx in (5e-6, 2.5e-6, 1.25e-6):
            r = verification.flat_plate(comm, dx, *extra)
            rows.append({"walls": label, "dx": dx, "particles": r["particles"], "l2": r["l2"],
                         "max": r["max"], "energy_error": r["energy_error"]})
    return rows


def every_rank(comm, values) -> np.ndarray:
    """``values`` of all ranks (each rank holds its own particles')."""
    return np.concatenate(comm.allgather(np.asarray(values)))


def normals(comm) -> list[dict]:
    """The normals of every rank's particles, so the figures are those of any rank count."""
    rows = []
    for method in ("void", "labels"):
        nz = every_rank(comm, verification.flat_face_normals(comm, 5e-6, method))
        rows.append({"case": "flat", "method": method, "half_angle": None, "count": int(nz.size),
                     "n_z": float(np.median(nz)), "min_n_z": float(nz.min()), "exact_n_z": 1.0,
                     "radial": None, "exact_radial": 0.0})
        for angle in sorted((page.STEEP_CONE, *page.CLOSE_CONES)):
            c = verification.cone_normals(comm, angle, method=method)
            n_z, radial = every_rank(comm, c["n_z"]), every_rank(comm, c["radial"])
            rows.append({"case": "cone", "method": method, "half_angle": angle,
                         "count": int(n_z.size), "n_z": float(np.median(n_z)),
                         "min_n_z": float(n_z.min()), "exact_n_z": c["exact_n_z"],
                         "radial": float(np.median(radial)),
                         "exact_radial": c["exact_radial"]})
    return rows


def energy(comm) -> list[dict]:
    rows = []
    for inner, surface in PAIRS:
        runs = [run_case(config("laser_27k", f"numerics.scheme={inner}",
                                f"numerics.surface_scheme={surface}", *extra), comm)["summary"]
                for extra in ((), ("numerics.coupling=rows",))]
        rows.append({"scheme": inner, "surface_scheme": surface, "coupling": runs[0]["coupling"],
                     "residual": runs[0]["energy"]["relative_residual"],
                     "residual_rows": runs[1]["energy"]["relative_residual"]})
    s = run_case(only(config("laser_27k", "numerics.scheme=PSE"), laser=True), comm)["summary"]
    rows.append({"scheme": "PSE", "surface_scheme": "PSE", "coupling": "laser only",
                 "residual": s["energy"]["relative_residual"], "residual_rows": None})
    return rows


def main():
    comm = world()
    record = {"flat_plate": flat_plates(comm),
              "power": [{"profile": profile, **{k: r[k] for k in ("dx", "power", "exact", "error")}}
                        for profile in ("as_printed", "normalised") for dx in (5e-6, 2.5e-6)
                        for r in [verification.absorbed_power(comm, dx, profile=profile)]],
              "losses": verification.hot_box_loss(comm),
              "normals": normals(comm), "energy": energy(comm)}
    if comm.is_root:
        (RESULTS / page.RESULT).write_text(json.dumps(record, indent=1) + "\n")
        (CHECKOUT / page.PAGE).write_text(page.page())
        print(page.page())


if __name__ == "__main__":
    main()

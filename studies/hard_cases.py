"""The drilling scene's hard cases, tried as a new user would (issue 22): a 5000 W pulse at
the default chi and at half of it, and beams narrower than the lattice resolves.

    source run/env.sh
    mpirun -n 2 .venv/bin/python studies/hard_cases.py     # about 2 minutes

Each run must end at its end time with no watchdog stop and its ledger closed; the
5000 W pulse's front moves tens of layers a step (the removal's cascade down the beam
columns), and its breakthrough time, interpolated within the step from the energy the
bottom particle had left, must not depend on the step (chi 0.25 against 0.125). Writes
``docs/results/hard_cases.json``: a row per run.
"""

from __future__ import annotations

import argparse
import json
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]

CASES = [
    ("5000 W, chi 0.25", ["effects.laser.power=5000"]),
    ("5000 W, chi 0.125", ["effects.laser.power=5000", "numerics.chi=0.125"]),
    ("2 um beam", ["effects.laser.beam_radius=2e-6"]),
    ("3 um beam", ["effects.laser.beam_radius=3e-6"]),
]


def main():
    from psph.cases import base
    from psph.config import scene as scenes
    from psph.parallel import world

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json", default=str(ROOT / "docs/results/hard_cases.json"))
    args = p.parse_args()
    comm = world()
    rows = []
    for name, overrides in CASES:
        cfg = scenes.load("drilling", ['output.dir=""', *overrides]).config
        s = base.run(cfg, comm)["summary"]
        rows.append({"case": name, "steps": s["steps"], "t_end": s["t_end"],
                     "dt": s["dt"] if "dt" in s else None,
                     "full_penetration": s["full_penetration"],
                     "penetration_time": s["penetration_time"],
                     "relative_residual": s["energy"]["relative_residual"],
                     "intact_face_W": (s.get("beam") or {}).get("intact_face_W")})
        if comm.is_root:
            r = rows[-1]
            print(f"{name:20s} steps {r['steps']:4d}  breakthrough "
                  f"{r['penetration_time'] * 1e6:.3f} us  residual {r['relative_residual']:.2e}",
                  flush=True)
    if comm.is_root:
        a, b = rows[0]["penetration_time"], rows[1]["penetration_time"]
        print(f"breakthrough at chi 0.25 / chi 0.125: {a / b:.4f}")
        pathlib.Path(args.json).write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()

"""Command line: ``[mpirun -n N] python -m psph [SCENE] [options]``.

SCENE is a scene file or the name of a built-in scene (``--list`` shows them); without
one, the default scene runs. Bad input prints one message and exits with status 2 on
every rank.
"""

from __future__ import annotations

import argparse
import json
import sys

DEFAULT_SCENE = "gaussian_pulse"

# shortcut flag -> scene key
SHORTCUTS = {
    "scheme": "numerics.scheme",
    "kernel": "numerics.kernel",
    "h_over_dx": "numerics.h_over_dx",
    "integrator": "numerics.integrator",
    "chi": "numerics.chi",
    "dx": "lattice.dx",
    "arrangement": "lattice.arrangement",
}


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m psph", description=__doc__.split("\n\n")[0])
    p.add_argument("scene", nargs="?", default=DEFAULT_SCENE, help="scene file or built-in name")
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a scene value (repeatable)")
    p.add_argument("--scheme", help="BSH, PSE, RKPM, CSPM, ICSPM or FMFS")
    p.add_argument("--kernel", help="cubic_spline or wendland_quintic")
    p.add_argument("--h-over-dx", dest="h_over_dx", help="smoothing length in units of dx")
    p.add_argument("--dx", help="particle spacing")
    p.add_argument("--arrangement", help="regular or jittered")
    p.add_argument("--integrator", help="euler or rk4")
    p.add_argument("--chi", help="time-step factor: dt = chi dx^2 / alpha")
    p.add_argument("--json", metavar="FILE", help="also write the result as JSON")
    p.add_argument("--check", action="store_true", help="validate the scene and exit")
    p.add_argument("--list", action="store_true", help="list the built-in scenes and exit")
    return p


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    from psph import scene as scenes

    if args.list:
        for name, path in scenes.builtin_scenes().items():
            print(f"{name:24s} {path}")
        return 0
    from psph.parallel import world

    comm = world()
    overrides = list(args.set)
    overrides += [f"{key}={getattr(args, flag)}" for flag, key in SHORTCUTS.items()
                  if getattr(args, flag) is not None]
    try:
        case, config = scenes.load(args.scene, overrides)
        error = None
    except scenes.SceneError as exc:
        error = str(exc)
    # every rank parses the same scene; agree before anyone runs, so all exit together
    errors = [e for e in comm.allgather(error) if e]
    if errors:
        if comm.is_root:
            print(f"psph: error: {errors[0]}", file=sys.stderr)
        return 2
    if args.check:
        if comm.is_root:
            print(f"{args.scene}: valid {case} scene: {config}")
        return 0
    from psph.cases import gaussian_pulse

    result = gaussian_pulse.run(config, comm)
    if comm.is_root:
        print(format_result(result))
        if args.json:
            with open(args.json, "w") as f:
                json.dump(result, f, indent=2)
    return 0


def format_result(r: dict) -> str:
    return (
        f"Gaussian pulse: {r['scheme']} {r['kernel']} h={r['h_over_dx']}dx dx={r['dx']} "
        f"{r['arrangement']} {r['integrator']} on {r['ranks']} rank(s)\n"
        f"  particles {r['particles']} (updated {r['updated']}), nnz {r['nnz']}, "
        f"fallback {r['fallback']}, steps {r['steps']} (dt {r['dt']:.6g}, t_end {r['t_end']:.6g})\n"
        f"  L2 error {r['L2']:.4e}   Linf error {r['Linf']:.4e}\n"
        f"  time: setup {r['time_setup']:.3f} s (lattice {r['time_lattice']:.3f}, "
        f"neighbours {r['time_neighbors']:.3f}, weights {r['time_weights']:.3f}), "
        f"loop {r['time_loop']:.3f} s"
    )


if __name__ == "__main__":
    sys.exit(main())

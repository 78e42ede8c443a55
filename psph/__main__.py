"""Command line: ``[mpirun -n N] python -m psph [SCENE] [options]``.

SCENE is a scene file or the name of a built-in scene (``--list`` shows them); without
one, the default scene runs: the seed's laser-drilling case at 27k particles. Bad
input prints one message and exits with status 2 on every rank, before anything is
written; a watchdog failure exits with status 3 after writing what was computed.
"""

from __future__ import annotations

import argparse
import json
import sys

DEFAULT_SCENE = "laser_27k"

# shortcut flag -> scene key, per case
SHORTCUTS = {
    "gaussian_pulse": {
        "scheme": "numerics.scheme", "kernel": "numerics.kernel",
        "h_over_dx": "numerics.h_over_dx", "integrator": "numerics.integrator",
        "chi": "numerics.chi", "dx": "lattice.dx", "arrangement": "lattice.arrangement",
    },
    "sheet": {
        "scheme": "numerics.scheme", "kernel": "numerics.kernel",
        "h_over_dx": "numerics.h_over_dx", "integrator": "numerics.integrator",
        "chi": "numerics.chi", "dx": "domain.dx", "out": "output.dir",
    },
}
EXIT_BAD_INPUT = 2
EXIT_WATCHDOG = 3


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m psph", description=__doc__.split("\n\n")[0])
    p.add_argument("scene", nargs="?", default=DEFAULT_SCENE,
                   help=f"scene file or built-in name (default: {DEFAULT_SCENE})")
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a scene value (repeatable), e.g. effects.laser.power=50")
    p.add_argument("--out", help="output directory (sets output.dir)")
    p.add_argument("--restart", metavar="DIR",
                   help="continue the run whose output directory is DIR from its last "
                        "checkpoint (same number of ranks)")
    p.add_argument("--scheme", help="BSH, PSE, RKPM, CSPM, ICSPM or FMFS")
    p.add_argument("--kernel", help="cubic_spline or wendland_quintic")
    p.add_argument("--h-over-dx", dest="h_over_dx", help="smoothing length in units of dx")
    p.add_argument("--dx", help="particle spacing")
    p.add_argument("--arrangement", help="regular or jittered (gaussian_pulse)")
    p.add_argument("--integrator", help="euler or rk4")
    p.add_argument("--chi", help="time-step factor: dt = chi dx^2 / alpha")
    p.add_argument("--json", metavar="FILE", help="also write the result as JSON")
    p.add_argument("--check", action="store_true",
                   help="validate the scene (and, for a sheet, its set-up and stability) "
                        "without running it")
    p.add_argument("--list", action="store_true", help="list the built-in scenes and exit")
    return p


def _overrides(args, case) -> list[str]:
    items = list(args.set)
    for flag, key in SHORTCUTS.get(case, {}).items():
        value = getattr(args, flag)
        if value is not None:
            items.append(f"{key}={json.dumps(value) if flag == 'out' else value}")
    return items


def _load(args, scenes):
    """Parse the scene twice if needed: shortcuts map to keys that depend on the case."""
    case = scenes.case_of(args.scene)
    unknown = [f for f in ("out", "arrangement") if getattr(args, f) is not None
               and f not in SHORTCUTS.get(case, {})]
    if unknown:
        raise scenes.SceneError(f"--{unknown[0]} does not apply to a {case} scene")
    return scenes.load(args.scene, _overrides(args, case))


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    from psph import scene as scenes

    if args.list:
        for name, path in scenes.builtin_scenes().items():
            print(f"{name:24s} {path}")
        return 0
    from psph.parallel import world

    comm = world()
    error = None
    scene = None
    restart = None
    try:
        if args.restart:
            scene, restart = _load_restart(args, scenes)
        else:
            scene = _load(args, scenes)
        if scene.case == "sheet" and comm.is_root:
            from psph.cases.sheet import check_output_dir

            error = check_output_dir(scene.config.output.dir)
    except scenes.SceneError as exc:
        error = str(exc)
    # every rank parses the same scene; agree before anyone runs, so all exit together
    errors = [e for e in comm.allgather(error) if e]
    if errors:
        return _fail(comm, errors[0], EXIT_BAD_INPUT)
    if scene.case == "gaussian_pulse":
        return _run_pulse(scene, args, comm)
    return _run_sheet(scene, args, comm, restart)


def _fail(comm, message, code) -> int:
    if comm.is_root:
        print(f"psph: error: {message}", file=sys.stderr)
    return code


def _run_pulse(scene, args, comm) -> int:
    if args.check:
        if comm.is_root:
            print(f"{args.scene}: valid {scene.case} scene: {scene.config}")
        return 0
    from psph.cases import gaussian_pulse

    try:
        result = gaussian_pulse.run(scene.config, comm)
    except gaussian_pulse.UnstableStep as exc:  # raised on every rank alike
        return _fail(comm, str(exc), EXIT_BAD_INPUT)
    if comm.is_root:
        print(format_pulse(result))
        _write_json(args.json, result)
    return 0


def _load_restart(args, scenes):
    """The scene stored in DIR's last checkpoint, writing on into DIR."""
    from psph.io import checkpoint

    path = checkpoint.latest_checkpoint(args.restart)
    if path is None or not (path / "state.json").exists():
        raise scenes.SceneError(f"--restart {args.restart!r}: no complete checkpoint there "
                                f"(expected {checkpoint.checkpoint_dir(args.restart)}/latest)")
    state = checkpoint.read_state(path)
    sections = state["scene"]
    sections["output"]["dir"] = str(args.restart)
    return scenes.sheet_from_dict(sections, source=str(path)), path


def _run_sheet(scene, args, comm, restart=None) -> int:
    from dataclasses import replace

    from psph.cases import sheet

    config = scene.config
    if args.check:
        try:
            sim = sheet.Simulation(config, comm)
        except sheet.SetupError as exc:
            return _fail(comm, str(exc), EXIT_BAD_INPUT)
        particles = comm.sum(sim.particles.n_owned)  # collective: outside the root branch
        if comm.is_root:
            st = sim.stability
            print(f"{args.scene}: valid sheet scene; {particles} "
                  f"particles, {sim.steps} steps of {sim.dt:.4g} s, chi {st['chi']} "
                  f"(stable up to {st['chi_stable']:.4g}), effects: "
                  f"{', '.join(e.name for e in sim.effects) or 'none'}")
        return 0
    try:
        result = sheet.run(replace(config), comm, restart=restart)
    except sheet.SetupError as exc:
        return _fail(comm, str(exc), EXIT_BAD_INPUT)
    except sheet.WatchdogError as exc:
        return _fail(comm, str(exc), EXIT_WATCHDOG)
    if comm.is_root:
        print(format_sheet(scene.name, result["summary"], config.output.dir))
        _write_json(args.json, result["summary"])
    return 0


def _write_json(path, data):
    if path:
        with open(path, "w") as f:
            json.dump(data, f, indent=2, default=float)


def format_pulse(r: dict) -> str:
    return (
        f"Gaussian pulse: {r['scheme']} {r['kernel']} h={r['h_over_dx']}dx dx={r['dx']} "
        f"{r['arrangement']} {r['integrator']} on {r['ranks']} rank(s)\n"
        f"  particles {r['particles']} (updated {r['updated']}; {r['boundary_rows_pse']} "
        f"one-sided rows with PSE), nnz {r['nnz']}, fallback {r['fallback']}, "
        f"blend {r['blend']:g} {r['blend_scheme'] if r['blend'] else ''}\n"
        f"  steps {r['steps']} (dt {r['dt']:.6g}, t_end {r['t_end']:.6g}); chi "
        f"{r['stability']['chi']} (stable up to {r['stability']['chi_stable']:.3g})\n"
        f"  L2 error {r['L2']:.4e}   Linf error {r['Linf']:.4e}\n"
        f"  time: setup {r['time_setup']:.3f} s (lattice {r['time_lattice']:.3f}, "
        f"neighbours {r['time_neighbors']:.3f}, weights {r['time_weights']:.3f}, "
        f"stable step {r['time_stability']:.3f}), "
        f"loop {r['time_loop']:.3f} s"
    )


def format_sheet(name: str, s: dict, out_dir: str) -> str:
    e = s["energy"]
    t = s["time"]
    lab = s["labels"]
    pen = (f"yes, at {s['penetration_time'] * 1e6:.2f} us" if s["full_penetration"] else "no")
    per_effect = ", ".join(f"{k} {v:.3f}" for k, v in t["per_effect"].items())
    cond = s["conditioning"] or {}
    lines = [
        f"{name}: {s['scheme']} inside, {s['surface_scheme']} on surfaces, {s['kernel']}, "
        f"h = {s['h_over_dx']} dx, dx = {s['dx'] * 1e6:.4g} um, {s['integrator']}, "
        f"{s['ranks']} rank(s)",
        f"  particles {s['particles']}, steps {s['steps']} of {s['dt'] * 1e6:.4g} us to "
        f"{s['t_end'] * 1e6:.4g} us; chi {s['stability']['chi']} (stable up to "
        f"{s['stability']['chi_stable']:.3g})",
        f"  effects: {', '.join(s['effects']) or 'none (conduction only)'}",
        f"  removed volume {s['removed_volume_pct']:.2f} % of the beam cylinder; "
        f"full penetration: {pen}; depth {s['penetration_depth'] * 1e6:.2f} um",
        f"  max T {s['max_temperature']:.1f} K; labels: interior {lab['interior']}, wall "
        f"{lab['wall']}, surface {lab['surface']}, removed {lab['removed']}",
        f"  energy: absorbed {e['absorbed']:.6g} J = stored {e['stored']:.6g} + lost "
        f"{e['lost']:.6g} + removed {e['removed_energy']:.6g} + residual {e['residual']:.3g} "
        f"(relative {e['relative_residual']:.2e})",
        f"  conditioning: fallback rows {s['fallback_rows']}, template rows "
        f"{s.get('template_rows', 0)}, cond max "
        f"{cond.get('max', float('nan')):.3g}, median {cond.get('median', float('nan')):.3g}",
        f"  time: setup {t['setup']:.3f} s (neighbours {t['neighbors']:.3f}, weights "
        f"{t['weights']:.3f}), loop {t['loop']:.3f} s ({per_effect})",
    ]
    if "memory" in s:
        m = s["memory"]
        lines.append(f"  memory: peak {m['total_gb']:.2f} GB over all ranks (per rank "
                     f"{', '.join(f'{r:.2f}' for r in m['peak_rss_gb'])} GB)")
    if out_dir:
        lines.append(f"  output: {out_dir}/ (diagnostics.csv, summary.json, fields.npz)")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())

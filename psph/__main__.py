"""Command line: ``[mpirun -n N] python -m psph [SCENE] [options]`` (or ``psph ...``).

SCENE is a scene file or the name of a built-in scene (``--list`` shows them); without
one, the default scene runs: the seed's laser-drilling case at 27k particles.
``python -m psph verify`` runs every closed-form verification case (:mod:`psph.studies.suite`). Bad
input prints one line ``psph: error: ...`` and exits with status 2 on every rank,
before anything is written (a run whose files would not fit on the disk too); a
watchdog failure exits with status 3 after writing what was computed; a file that
cannot be written (a full disk) with status 4, the last checkpoint kept. Anything else
that one rank raises ends every rank, within seconds, with one line
``psph: error: rank R: <cause>`` and status 1 (:mod:`psph.parallel.abort`); ``--debug``
adds the traceback.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from psph.errors import EXIT_BAD_INPUT, SceneError, SetupError

DEFAULT_SCENE = "laser_27k"
FLAGS = ("scheme", "kernel", "h_over_dx", "dx", "arrangement", "integrator", "chi", "out")


class _Parser(argparse.ArgumentParser):
    """Usage errors are bad input like any other: one line, status 2, on every rank."""

    def error(self, message):
        raise SceneError(f"{message} (see python -m psph --help)")


def parser() -> argparse.ArgumentParser:
    p = _Parser(prog="python -m psph",
                description="Run a psph scene (a TOML file or a built-in scene; --list shows "
                            "them) on one rank or under mpirun. Bad input exits with status 2, "
                            "a watchdog stop with status 3.")
    p.add_argument("scene", nargs="?", default=None,
                   help=f"scene file or built-in name (default: {DEFAULT_SCENE})")
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a scene value (repeatable), e.g. effects.laser.power=50")
    p.add_argument("--out", help="output directory (sets output.dir)")
    p.add_argument("--restart", metavar="DIR",
                   help="continue the run whose output directory is DIR from its last "
                        "checkpoint (on any number of ranks)")
    p.add_argument("--scheme", help="BSH, PSE, RKPM, CSPM, ICSPM or FMFS")
    p.add_argument("--kernel", help="cubic_spline or wendland_quintic")
    p.add_argument("--h-over-dx", dest="h_over_dx", help="smoothing length in units of dx")
    p.add_argument("--dx", help="particle spacing")
    p.add_argument("--arrangement", help="regular or jittered (gaussian_pulse)")
    p.add_argument("--integrator", help="euler, rk4 or rkc")
    p.add_argument("--chi", help="time-step factor: dt = chi dx^2 / alpha")
    p.add_argument("--json", metavar="FILE", help="also write the result as JSON")
    p.add_argument("--check", action="store_true",
                   help="validate the scene, set it up and check its stability, without "
                        "running it")
    p.add_argument("--list", action="store_true", help="list the built-in scenes and exit")
    p.add_argument("--debug", action="store_true",
                   help="print the full traceback of an error (also: PSPH_DEBUG=1)")
    return p


def _overrides(args, config_class) -> list[str]:
    """The ``--set`` items and the shortcut flags as scene keys of the scene's case."""
    from psph.config import shortcuts

    items = list(args.set)
    if config_class is None:  # an unknown or missing case: parsing names the problem
        return items
    keys = shortcuts(config_class)
    for flag in FLAGS:
        value = getattr(args, flag)
        if value is None:
            continue
        if flag not in keys:
            raise SceneError(f"--{flag.replace('_', '-')} does not apply to case "
                             f"{config_class.case!r}; its flags: "
                             f"{', '.join('--' + k.replace('_', '-') for k in keys)}")
        items.append(f"{keys[flag]}={json.dumps(value) if flag == 'out' else value}")
    return items


def _load(args):
    """The scene of the command line (from a checkpoint with ``--restart``), and the
    checkpoint to continue from (or None)."""
    from psph import api
    from psph.config import scene as scenes

    if args.restart:
        if args.scene is not None or args.set or any(getattr(args, f) for f in FLAGS):
            raise SceneError("--restart DIR takes the scene and every value from DIR's last "
                             "checkpoint; give no scene, --set or flag with it")
        return api.checkpoint_scene(args.restart)
    name = args.scene if args.scene is not None else DEFAULT_SCENE
    return scenes.load(name, _overrides(args, scenes.case_of(name))), None


def _output_problem(scene, args) -> str | None:
    """Why the scene's output directory or ``--json`` file cannot be written (or None)."""
    from psph.io.results import check_output_dir

    output = getattr(scene.config, "output", None)
    return check_output_dir(output.dir if output is not None else "") or _check_json_path(
        args.json)


def _check_json_path(path) -> str | None:
    if not path:
        return None
    p = Path(path).absolute()
    if p.is_dir():
        return f"--json {path!r} is a directory"
    if not p.parent.is_dir() or not os.access(p.parent, os.W_OK):
        return f"--json {path!r} cannot be written: {str(p.parent)!r} is not a writable directory"
    return None


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["verify"]:  # the closed-form cases (psph/studies/suite.py)
        from psph.studies import suite as verify

        return verify.main(argv[1:])
    try:
        args = parser().parse_args(argv)
    except SceneError as exc:
        args, early = None, str(exc)
    else:
        early = None
    if args is not None and args.list:
        from psph.config.scene import builtin_scenes

        for name, path in builtin_scenes().items():
            print(f"{name:24s} {path}")
        return 0
    from psph.parallel import launched, world
    from psph.parallel.abort import guard

    debug = args.debug if args is not None else "--debug" in argv
    if not launched():  # a world of one: say bad input without starting MPI
        try:
            scene, restart = _checked(args, early)
        except (SceneError, SetupError) as exc:
            return _fail(None, str(exc), EXIT_BAD_INPUT)
        comm = world()
        return guard(comm, lambda: _run(scene, restart, args, comm), debug=debug)
    comm = world()
    return guard(comm, lambda: _run(*_agreed(args, early, comm), args, comm), debug=debug)


def _checked(args, early):
    """The scene and checkpoint of the command line, its files checked (one rank)."""
    if early:
        raise SceneError(early)
    scene, restart = _load(args)
    problem = _output_problem(scene, args)
    if problem:
        raise SceneError(problem)
    return scene, restart


def _agreed(args, early, comm):
    """:func:`_checked` on every rank (the files on the root rank's view), agreed on
    before anyone runs: every rank parses the same scene, so all exit together."""
    scene, restart, error = None, None, early
    if error is None:
        try:
            scene, restart = _load(args)
        except (SceneError, SetupError) as exc:
            error = str(exc)
    if error is None and comm.is_root:
        error = _output_problem(scene, args)
    errors = [e for e in comm.allgather(error) if e]
    if errors:
        raise SceneError(errors[0])
    return scene, restart


def _run(scene, restart, args, comm) -> int:
    """Set up and run (or ``--check``) the scene: the exit status; any error goes to the
    abort net (:mod:`psph.parallel.abort`), which ends every rank with one line."""
    from psph.cases import base
    from psph.io import disk

    case, sim = base.prepare(scene.config, comm)
    if args.check:
        lines = [case.check_summary(sim), base.disk_need(case, sim)]  # collective
        if comm.is_root:
            print("\n".join(f"{scene.name}: {line}" for line in lines if line))
        return 0
    # the disk the run will need, before its first step: on stderr, with the progress
    # and the warnings, so that stdout stays the result (the main job's record)
    result = base.execute(case, sim, restart=restart, progress=None, announce=lambda line: print(
        f"{scene.name}: {line}", file=sys.stderr, flush=True))
    if comm.is_root:
        print(case.report(result, scene.name))
    if args.json:
        text = json.dumps(case.json_result(result), indent=2, default=float)
        disk.write(comm, "json", args.json, lambda: Path(args.json).write_text(text))
    return 0


def _fail(comm, message, code) -> int:
    if comm is None or comm.is_root:
        from psph.parallel.abort import say

        say(message)
    return code


if __name__ == "__main__":
    sys.exit(main())

"""What a case is, the registry of cases, and the one way every case runs.

A case (:class:`Case`) says only what differs between problems: its plan for the
set-up (the lattice, which rows are fixed or get the surface scheme), its initial
field, its effects and checks, what a step reports, and what the run returns. The rest
is shared: :func:`psph.stepping.discretisation.build`,
:class:`psph.stepping.simulation.Simulation` and :func:`psph.stepping.driver.run_loop`. A case is also an observer of its own loop (its
``finish`` computes the result), and a checkpoint component (``state`` /
``restore``).

:func:`register` ties a case class to its configuration class (:mod:`psph.config`);
:func:`run` runs any registered configuration.
"""

from __future__ import annotations

from typing import ClassVar

from psph.stepping.driver import run_loop
from psph.errors import SetupError
from psph.io.results import check_output_dir

_CASES: dict[type, type] = {}


def register(cls: type) -> type:
    """Class decorator: ``cls`` runs configurations of ``cls.Config``."""
    _CASES[cls.Config] = cls
    return cls


def case_class(config) -> type:
    """The case class that runs ``config`` (by its configuration class)."""
    try:
        return _CASES[type(config)]
    except KeyError:
        names = ", ".join(c.case for c in _CASES)
        raise TypeError(f"no case runs a {type(config).__name__}; cases: {names}") from None


class Case:
    """The base of every case. Subclasses set ``Config`` and implement
    :meth:`simulation`, :meth:`finish` and :meth:`report`."""

    Config: ClassVar[type]

    def __init__(self, config, comm):
        self.config = config
        self.comm = comm
        self.result = None

    @property
    def name(self) -> str:
        return self.Config.case

    @property
    def out_dir(self) -> str:
        """The output directory (``""``: none)."""
        output = getattr(self.config, "output", None)
        return output.dir if output is not None else ""

    def simulation(self):
        """Set up and return the :class:`psph.stepping.simulation.Simulation` (collective)."""
        raise NotImplementedError

    def observers(self, sim, keep_fields=False, progress=None) -> list:
        """The observers of the run, in order, this case last (it computes the result)."""
        return [self]

    def after_restore(self, sim) -> None:
        """Make derived data consistent after a checkpoint was restored."""

    def state(self) -> dict:
        return {}

    def restore(self, state: dict) -> None:
        pass

    def check_summary(self, sim) -> str:
        """One line for ``--check``: the set-up a run would have (collective)."""
        raise NotImplementedError

    def report(self, result: dict, scene_name: str) -> str:
        """The run's result for a person (the command line prints it)."""
        raise NotImplementedError

    def json_result(self, result: dict) -> dict:
        """What ``--json`` writes."""
        return result


def prepare(config, comm):
    """The case of ``config`` and its simulation, set up (collective)."""
    case = case_class(config)(config, comm)
    problem = comm.bcast(check_output_dir(case.out_dir) if comm.is_root else None)
    if problem:
        raise SetupError(problem)
    return case, case.simulation()


def _wire(case, sim, keep_fields=False, progress=None, observers=()) -> tuple[list, dict]:
    """The observers of the run, bound to its components, and the components (creates
    nothing on disk)."""
    from psph.io import checkpoint

    watchers = case.observers(sim, keep_fields=keep_fields, progress=progress)
    watchers = [*watchers[:-1], *observers, watchers[-1]]  # the case stays last
    parts = checkpoint.components(sim, case, watchers)
    for watcher in watchers:
        if hasattr(watcher, "bind"):
            watcher.bind(parts)
    return watchers, parts


def disk_need(case, sim, watchers=None) -> str | None:
    """The line that states the disk the run will need from its current step (what each
    observer will write, with counts), or None if it writes no files (collective).
    Raises :class:`SetupError` on every rank if that exceeds the free space, unless
    ``output.check_disk = false``."""
    from psph.io.disk import check_need

    if not case.out_dir:
        return None
    watchers = _wire(case, sim, progress=False)[0] if watchers is None else watchers
    items = [w.disk_need(sim) for w in watchers if hasattr(w, "disk_need")]
    return check_need(case.comm, case.out_dir, items, case.config.output.check_disk)


def execute(case, sim, keep_fields=False, progress=None, restart=None, observers=(),
            announce=None) -> dict:
    """Run a prepared case (:func:`prepare`) to its end; every rank returns its result.

    ``restart``: a checkpoint directory to continue from (any number of ranks);
    ``observers``: more observers of the loop, called before the case's own last one;
    ``announce``: called on the root rank with the line of :func:`disk_need` before
    the first step. A run that would not fit on the disk is refused here, before
    anything is written (:class:`SetupError`).
    """
    from psph.io import checkpoint

    watchers, parts = _wire(case, sim, keep_fields, progress, observers)
    if restart is not None:
        state = checkpoint.read_state(restart)
        checkpoint.restore(restart, sim.comm, parts, state)
        case.after_restore(sim)
    line = disk_need(case, sim, watchers)
    if line and announce is not None and case.comm.is_root:
        announce(line)
    run_loop(sim, watchers)
    return case.result


def run(config, comm, keep_fields=False, progress=None, restart=None, observers=()) -> dict:
    """Set up and run ``config`` on ``comm`` (:func:`prepare`, :func:`execute`)."""
    case, sim = prepare(config, comm)
    return execute(case, sim, keep_fields=keep_fields, progress=progress, restart=restart,
                   observers=observers)

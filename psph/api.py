"""The Python entry points, for notebooks and study scripts.

>>> import psph
>>> scene = psph.load("laser_27k", ["numerics.scheme=BSH", "domain.dx=5e-6"])
>>> result = psph.run(scene, keep_fields=True)
>>> result["summary"]["removed_volume_pct"], result["series"][-1]["max_temperature"]

``run`` works on one rank or under ``mpirun`` (pass a sub-communicator as ``comm`` to
run on part of the world); every rank gets the same summary and series, and the
fields (gathered by global id) on the root rank.

Under MPI, ``run``, ``resume`` and ``prepare`` work inside the abort net
(:mod:`psph.parallel.abort`): an error raised on every rank together (bad input, a
watchdog stop, a full disk: :mod:`psph.errors`) is raised again on every rank, and
anything one rank raises alone (a bug, an observer of yours) ends every rank within
seconds with one line ``psph: error: rank R: <cause>`` and an MPI Abort, instead of
leaving the others waiting forever. ``abort_on_error=False`` leaves the net out: then
every error is raised where it happens, and a rank that raises alone leaves the others
waiting (for callers with a net of their own).
"""

from __future__ import annotations

from dataclasses import replace

from psph.config import scene as _scene
from psph.errors import SceneError


def load(name_or_path: str, overrides=()) -> _scene.Scene:
    """Read a scene file or built-in scene and apply ``section.key=value`` overrides."""
    return _scene.load(name_or_path, overrides)


def _config(scene, out):
    config = scene.config if isinstance(scene, _scene.Scene) else scene
    if out is not None:
        if not hasattr(config, "output"):
            raise SceneError(f"out = {out!r}: case {config.case!r} writes no files (it has no "
                             f"[output] section)")
        config = replace(config, output=replace(config.output, dir=out))
    return config


def _netted(comm, work, abort_on_error):
    """``work(comm)`` on ``comm`` (the world by default), in the abort net under MPI."""
    from psph.parallel import world
    from psph.parallel.abort import guard

    comm = world() if comm is None else comm
    if not abort_on_error or comm.size == 1:
        return work(comm)
    return guard(comm, lambda: work(comm), raise_agreed=True)


def run(scene, comm=None, keep_fields: bool = False, out: str | None = None,
        progress=False, observers=(), abort_on_error: bool = True) -> dict:
    """Run a :class:`psph.config.scene.Scene` (or a bare case configuration).

    ``out`` overrides the scene's output directory (``""`` writes nothing); ``progress``
    shows a progress bar on the root rank (None: only on a terminal); ``observers``:
    more observers of the loop (:mod:`psph.stepping.driver`); ``abort_on_error``: under MPI, an
    error on one rank alone ends every rank (see above). Returns the case's result: for
    a sheet ``{"summary", "series", "fields"}``, for the Gaussian pulse its result dict.
    """
    from psph.cases import run as run_case

    config = _config(scene, out)
    return _netted(comm, lambda c: run_case(config, c, keep_fields=keep_fields,
                                            progress=progress, observers=observers),
                   abort_on_error)


def prepare(scene, comm=None, out: str | None = None, abort_on_error: bool = True):
    """Set up a scene without running it: ``(case, simulation)`` (collective); step it
    with ``simulation.step()``."""
    from psph.cases import prepare

    config = _config(scene, out)
    return _netted(comm, lambda c: prepare(config, c), abort_on_error)


def resume(out_dir: str, comm=None, keep_fields: bool = False, progress=False,
           abort_on_error: bool = True) -> dict:
    """Continue the run whose output directory is ``out_dir`` from its last checkpoint,
    on any number of ranks, writing on into ``out_dir``."""
    from psph.cases import run as run_case

    def work(c):
        scene, path = checkpoint_scene(out_dir)
        return run_case(scene.config, c, keep_fields=keep_fields, progress=progress,
                        restart=path)

    return _netted(comm, work, abort_on_error)


def checkpoint_scene(out_dir: str):
    """``(scene, checkpoint path)`` of the last complete checkpoint in ``out_dir``, the
    scene writing on into ``out_dir``; :class:`SceneError` if there is none."""
    from psph.io import checkpoint

    path = checkpoint.latest_checkpoint(out_dir)
    if path is None or not (path / "state.json").is_file():
        raise SceneError(f"--restart {str(out_dir)!r}: no complete checkpoint there "
                         f"(expected {checkpoint.checkpoint_dir(out_dir)}/latest)")
    state = checkpoint.read_state(path)
    data = state["scene"]
    data["output"]["dir"] = str(out_dir)
    return _scene.from_data(data, source=str(path)), path

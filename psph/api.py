"""The Python entry points, for notebooks and study scripts.

>>> import psph
>>> scene = psph.load("laser_27k", ["numerics.scheme=BSH", "domain.dx=5e-6"])
>>> result = psph.run(scene, keep_fields=True)
>>> result["summary"]["removed_volume_pct"], result["series"][-1]["max_temperature"]

``run`` works on one rank or under ``mpirun`` (pass a sub-communicator as ``comm`` to
run on part of the world); every rank gets the same summary and series, and the
fields (gathered by global id) on the root rank.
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


def run(scene, comm=None, keep_fields: bool = False, out: str | None = None,
        progress=False, observers=()) -> dict:
    """Run a :class:`psph.config.scene.Scene` (or a bare case configuration).

    ``out`` overrides the scene's output directory (``""`` writes nothing); ``progress``
    shows a progress bar on the root rank (None: only on a terminal); ``observers``:
    more observers of the loop (:mod:`psph.stepping.driver`). Returns the case's result: for a
    sheet ``{"summary", "series", "fields"}``, for the Gaussian pulse its result dict.
    """
    from psph.cases import run as run_case
    from psph.parallel import world

    comm = world() if comm is None else comm
    return run_case(_config(scene, out), comm, keep_fields=keep_fields, progress=progress,
                    observers=observers)


def prepare(scene, comm=None, out: str | None = None):
    """Set up a scene without running it: ``(case, simulation)`` (collective); step it
    with ``simulation.step()``."""
    from psph.cases import prepare
    from psph.parallel import world

    return prepare(_config(scene, out), world() if comm is None else comm)


def resume(out_dir: str, comm=None, keep_fields: bool = False, progress=False) -> dict:
    """Continue the run whose output directory is ``out_dir`` from its last checkpoint,
    on any number of ranks, writing on into ``out_dir``."""
    from psph.cases import run as run_case
    from psph.parallel import world

    scene, path = checkpoint_scene(out_dir)
    return run_case(scene.config, world() if comm is None else comm, keep_fields=keep_fields,
                    progress=progress, restart=path)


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

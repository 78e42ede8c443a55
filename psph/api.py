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

from psph import scene as _scene


def load(name_or_path: str, overrides=()) -> _scene.Scene:
    """Read a scene file or built-in scene and apply ``section.key=value`` overrides."""
    return _scene.load(name_or_path, overrides)


def run(scene, comm=None, keep_fields: bool = False, out: str | None = None,
        progress=False) -> dict:
    """Run a :class:`psph.scene.Scene` (or a bare case configuration).

    ``out`` overrides the scene's output directory (``""`` writes nothing); ``progress``
    shows a progress bar on the root rank (None: only on a terminal). Returns the
    case's result: for a sheet ``{"summary", "series", "fields"}``, for the Gaussian
    pulse its result dict.
    """
    from psph.parallel import world

    comm = world() if comm is None else comm
    config = scene.config if isinstance(scene, _scene.Scene) else scene
    from psph.cases import gaussian_pulse, sheet

    if isinstance(config, gaussian_pulse.GaussianPulse):
        return gaussian_pulse.run(config, comm, keep_field=keep_fields)
    if out is not None:
        config = replace(config, output=replace(config.output, dir=out))
    return sheet.run(config, comm, keep_fields=keep_fields, progress=progress)

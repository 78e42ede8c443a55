"""The errors a run can end with, and the command line's exit status for each.

Every message names what is wrong: the key, the value and the legal choices.

- :class:`SceneError`: the scene cannot be read or is not valid (exit status 2);
- :class:`SetupError`: the scene is valid but cannot run on these ranks or this machine
  (exit status 2), with :class:`UnstableStep` for a time step above the stability limit;
- :class:`WatchdogError`: the run produced a non-finite or out-of-bounds temperature
  (exit status 3, after writing what was computed);
- :class:`OutputError`: a file of the run could not be written, a full disk say (exit
  status 4); the run's last complete checkpoint stays, for ``--restart``.

Each is raised on every rank at once, with the same message. Anything else one rank
raises (a bug, a user's observer) ends every rank through the abort net
(:mod:`psph.parallel.abort`) with status 1, or the status of its class above.
"""

from __future__ import annotations

EXIT_BAD_INPUT = 2
EXIT_WATCHDOG = 3
EXIT_OUTPUT = 4
EXIT_FAULT = 1


class SceneError(ValueError):
    """A scene that cannot be run; the message names the key, the value and the choices."""


class SetupError(ValueError):
    """A scene that parses but cannot run (raised on every rank at once)."""


class UnstableStep(SetupError):
    """``chi`` is above the stability limit of the assembled operator (raised on every
    rank, with the same message)."""


class WatchdogError(RuntimeError):
    """The run produced a non-finite or out-of-bounds temperature."""


class OutputError(RuntimeError):
    """A file of the run could not be written (raised on every rank, with the same
    message: the rank, the path, the cause and the free space there)."""

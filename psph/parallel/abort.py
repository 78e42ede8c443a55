"""The abort net: a fault on one rank ends every rank, with one line.

Every entry point runs its work through :func:`guard`: the command line's run and
``psph verify`` (which print the line and return the exit status), and ``psph.run``,
``psph.resume`` and ``psph.prepare`` under MPI (which raise). When the work raises on
a rank, that rank goes to meet the others on a communicator of its own
(:meth:`psph.parallel.comm.Communicator.channel`, so no collective of the run can match
it) and waits there at most :data:`GRACE` seconds:

- every rank came: they all raised together, as they do after a collective that agreed
  on the outcome (bad input, a set-up error, a watchdog stop, a full disk). The root
  rank prints one line ``psph: error: <message>`` and every rank returns the exit
  status (with ``raise_agreed``, every rank raises its error instead);
- a rank did not come: it waits in a collective that the failing rank will never
  reach. The failing rank prints ``psph: error: rank R: <cause>`` and calls MPI Abort
  with the exit status of its error, which ends every rank; mpirun exits with it.

The exit status: 2 for bad input (:class:`~psph.errors.SceneError`,
:class:`~psph.errors.SetupError`, running out of memory), 3 for the watchdog, 4 for an
output that could not be written, 1 for anything else (a bug, a user's observer).
There is no traceback unless asked for: ``--debug`` on the command line, or
``PSPH_DEBUG=1`` in the environment (every failing rank prints its own).
"""

from __future__ import annotations

import os
import sys
import traceback

from psph.errors import (EXIT_BAD_INPUT, EXIT_FAULT, EXIT_OUTPUT, EXIT_WATCHDOG, OutputError,
                         SceneError, SetupError, WatchdogError)

GRACE = 5.0
"""Seconds a failing rank waits for the others in the net before it aborts them. Ranks
that fail together (after a collective) arrive within milliseconds of each other."""

DEBUG_VARIABLE = "PSPH_DEBUG"
"""``PSPH_DEBUG=1`` prints the full traceback of a failing rank (like ``--debug``)."""

_CODES = ((SceneError, EXIT_BAD_INPUT), (SetupError, EXIT_BAD_INPUT),
          (MemoryError, EXIT_BAD_INPUT), (WatchdogError, EXIT_WATCHDOG),
          (OutputError, EXIT_OUTPUT), (KeyboardInterrupt, 130))
_OWN = (SceneError, SetupError, WatchdogError, OutputError)  # their message says it all


def debugging(flag: bool = False) -> bool:
    """Whether to print tracebacks: ``flag`` (``--debug``) or ``PSPH_DEBUG`` set."""
    return bool(flag) or os.environ.get(DEBUG_VARIABLE, "") not in ("", "0")


def exit_code(exc: BaseException) -> int:
    """The command line's exit status for ``exc``."""
    if isinstance(exc, SystemExit):
        return exc.code if isinstance(exc.code, int) and exc.code else EXIT_FAULT
    for kind, code in _CODES:
        if isinstance(exc, kind):
            return code
    return EXIT_FAULT


def cause(exc: BaseException) -> str:
    """What went wrong, in one line."""
    if isinstance(exc, _OWN):
        text = str(exc)
    elif isinstance(exc, MemoryError):
        text = ("out of memory" + (f" ({exc})" if str(exc) else "") + "; use a coarser dx, a "
                "smaller numerics.h_over_dx or more nodes")
    elif isinstance(exc, KeyboardInterrupt):
        text = "interrupted"
    else:
        text = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
    return " ".join(text.split())


def say(message: str) -> None:
    """Print ``psph: error: message`` (one line) to stderr, now."""
    sys.stdout.flush()
    print(f"psph: error: {' '.join(str(message).split())}", file=sys.stderr, flush=True)


def end(comm, message: str, code: int) -> None:
    """Print ``message`` (one line) and end every rank now, with status ``code`` (MPI
    Abort): for a rank that knows the others wait where it will never be."""
    say(message)
    comm.abort(code)


def alone(exc: BaseException) -> BaseException:
    """Mark ``exc`` as known to be this rank's only (the others did not come to agree on
    it): the net aborts at once instead of waiting for them."""
    exc.psph_alone = True
    return exc


def guard(comm, work, *, raise_agreed: bool = False, debug: bool = False):
    """``work()`` under the net on ``comm``: its result, or, when it raises, the exit
    status (after the one line), or the error again on every rank (``raise_agreed``,
    when every rank raised), or an MPI Abort of every rank (when one rank raised alone).

    On one rank there is nobody to wait for: the line and the status (or, with
    ``raise_agreed``, the error itself)."""
    channel = comm.channel() if comm.size > 1 else None
    try:
        result = work()
    except BaseException as exc:  # noqa: BLE001 - every fault, the net's whole point
        return _caught(comm, channel, exc, raise_agreed, debugging(debug))
    if channel is not None:
        channel.free()
    return result


def _caught(comm, channel, exc, raise_agreed, debug):
    code, message = exit_code(exc), cause(exc)
    if debug:
        where = f" on rank {comm.rank}" if comm.size > 1 else ""
        print(f"psph: traceback{where}:", file=sys.stderr)
        traceback.print_exception(exc, file=sys.stderr)
        sys.stderr.flush()
    if channel is None:
        if raise_agreed or (isinstance(exc, SystemExit) and not exc.code):
            raise exc
        say(message)
        return code
    met = None if getattr(exc, "psph_alone", False) else channel.settle(message, GRACE, code)
    if met is None:  # the others are stuck where this rank will never be
        end(comm, message if message.startswith("rank ") else f"rank {comm.rank}: {message}",
            code)
        return code
    channel.free()
    if raise_agreed:
        raise exc
    rank, code, first = met[0]
    same = all(m[2] == first for m in met)
    if comm.is_root:
        say(first if same or first.startswith("rank ") else f"rank {rank}: {first}")
    return code

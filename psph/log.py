"""Rank-aware logging: the root rank logs from INFO up, the other ranks only warnings.

    from psph.log import logger
    logger(comm).info("...")        # printed once, by rank 0
    logger(comm).warning("...")     # printed by whichever rank hits it
"""

from __future__ import annotations

import logging
import sys

_CONFIGURED = {}


def logger(comm) -> logging.Logger:
    """The ``psph`` logger, configured for this rank (again only if the rank changed)."""
    log = logging.getLogger("psph")
    if _CONFIGURED.get("as") != (comm.rank, comm.size):
        _CONFIGURED["as"] = (comm.rank, comm.size)
        handler = logging.StreamHandler(sys.stderr)
        prefix = "psph" if comm.size == 1 else f"psph[{comm.rank}]"
        handler.setFormatter(logging.Formatter(f"{prefix}: %(levelname)s: %(message)s"))
        log.handlers[:] = [handler]
        log.propagate = False
        log.setLevel(logging.INFO if comm.rank == 0 else logging.WARNING)
    return log

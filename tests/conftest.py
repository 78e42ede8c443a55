"""Shared fixtures, and the MPI safety net.

Under ``mpirun`` a test that fails on one rank would leave the other ranks waiting in
a collective forever. The hook below aborts the whole MPI job as soon as any test
report fails on any rank, so the run fails instead of hanging (pytest-timeout with
``--timeout-method=thread`` is the second line of defence). Ranks other than 0 keep
quiet so that the report is printed once.
"""

from __future__ import annotations

import os
import sys

import pytest

from psph.parallel import launched, world


def pytest_configure(config):
    # Outside mpirun this process is the only rank: leave MPI alone (pytest-xdist starts
    # its workers from here, and a worker must not inherit an initialised MPI).
    if launched() and world().rank != 0:
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - lives as long as the run
        reporter = config.pluginmanager.getplugin("terminalreporter")
        if reporter is not None:
            reporter._tw._file = sys.stdout


def pytest_runtest_logreport(report):
    if not (report.failed and launched()):
        return
    comm = world()
    if comm.size > 1:
        sys.stderr.write(
            f"\n[rank {comm.rank}] {report.nodeid} failed ({report.when}); aborting all ranks\n"
            f"{report.longreprtext}\n"
        )
        sys.stderr.flush()
        comm.abort(1)


def pytest_collection_modifyitems(config, items):
    if not launched() or world().size < 2:
        skip = pytest.mark.skip(reason="needs mpirun -n 2 or more")
        for item in items:
            if "mpi" in item.keywords:
                item.add_marker(skip)


@pytest.fixture(scope="session")
def comm():
    return world()

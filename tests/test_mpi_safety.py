"""The MPI layer's guarantees that are checked from a serial run."""

import pathlib
import re
import subprocess
import sys

from psph.studies.launch import mpi_env

ROOT = pathlib.Path(__file__).resolve().parent.parent
MPIRUN = ["mpirun", "-n", "2"]
ENV = mpi_env()


def test_a_test_failing_on_one_rank_fails_the_run_instead_of_hanging():
    probe = ROOT / "tests" / "probes" / "probe_fail_on_one_rank.py"
    proc = subprocess.run(
        MPIRUN + [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(probe)],
        cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode != 0
    assert "deliberate failure on rank 1" in proc.stdout + proc.stderr


def test_mpi4py_is_imported_only_behind_the_seam():
    pattern = re.compile(r"^\s*(from\s+mpi4py|import\s+mpi4py)", re.M)
    offenders = [
        str(p.relative_to(ROOT))
        for p in (ROOT / "psph").rglob("*.py")
        if pattern.search(p.read_text()) and p.relative_to(ROOT).parts[1] not in ("parallel", "io")
    ]
    assert offenders == []

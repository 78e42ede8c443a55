"""The committed records of runs: what a command printed, kept in ``docs/results/`` (the
main job's ``main_job.txt``, the blade's ``drill_blade.txt``), and the figures read from
them."""

from __future__ import annotations

import re

from psph.studies.results import RESULTS

MAIN_JOB = "main_job.txt"  # source run/env.sh; mpirun -n 2 .venv/bin/python -m psph
BLADE = "drill_blade.txt"  # mpirun -n 2 ... -m psph examples/parts/drill_blade.toml --out out/drill_blade


def record(results=RESULTS, name: str = MAIN_JOB) -> str:
    return (results / name).read_text()


def field(pattern: str, text: str) -> str:
    """The first group of ``pattern`` in ``text`` (an error names what is missing)."""
    m = re.search(pattern, text)
    if m is None:
        raise ValueError(f"the record has no {pattern!r}")
    return m.group(1)

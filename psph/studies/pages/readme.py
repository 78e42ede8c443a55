"""The README's sample output: the committed record of the main job,
``docs/results/main_job.txt``, which is what

    source run/env.sh; mpirun -n 2 .venv/bin/python -m psph > docs/results/main_job.txt

prints (``bash run/main.sh`` runs the same command after the set-up)."""

from __future__ import annotations

import re

from psph.studies.results import RESULTS

PAGE = "README.md"
RECORD = "main_job.txt"


def record(results=RESULTS) -> str:
    return (results / RECORD).read_text()


def field(pattern: str, text: str) -> str:
    """The first group of ``pattern`` in ``text`` (an error names what is missing)."""
    m = re.search(pattern, text)
    if m is None:
        raise ValueError(f"the main job's record has no {pattern!r}")
    return m.group(1)


def spans(results=RESULTS) -> dict[str, str]:
    text = record(results)
    particles = int(field(r"particles (\d+)", text))
    return {"main_job": "```\n" + text.rstrip("\n") + "\n```",
            "main_job_particles": f"{particles:,}"}

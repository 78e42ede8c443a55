"""The README's generated figures: its sample output, the committed record of the main
job (``docs/results/main_job.txt``), which is what

    source run/env.sh; mpirun -n 2 .venv/bin/python -m psph > docs/results/main_job.txt

prints (``bash run/main.sh`` runs the same command after the set-up); the blade's figures
from the record of its run (``docs/results/drill_blade.txt``, with a warm JIT cache:

    mpirun -n 2 .venv/bin/python -m psph examples/parts/drill_blade.toml \\
        --out out/drill_blade > docs/results/drill_blade.txt

); and the 72-run study's (:func:`.laser_model.study`, ``laser_study_elapsed.json``)."""

from __future__ import annotations

import json

from psph.studies.pages.laser_model import study
from psph.studies.pages.records import BLADE, field, record
from psph.studies.results import RESULTS

PAGE = "README.md"


def blade(results=RESULTS) -> dict[str, str]:
    text = record(results, BLADE)
    setup, loop = (float(field(rf"{k} ([\d.]+) s", text)) for k in ("setup", "loop"))
    through = float(field(r"full penetration: yes, at ([\d.]+) us", text))
    residual = float(field(r"\(relative ([\d.e+-]+)\)", text))
    particles = int(field(r"particles (\d+)", text))
    return {"blade_penetration": f"{through:.0f}",
            "blade_particles": f"{particles:,}",
            "blade_time": f"{setup + loop:.1f}", "blade_ranks": field(r"(\d+) rank\(s\)", text),
            "blade_residual": f"{residual:.0e}"}


def studies(results=RESULTS) -> dict[str, str]:
    figures = study(results)
    elapsed = json.loads((results / "laser_study_elapsed.json").read_text())
    return {"study_valid": figures["study_valid"], "seed_time": figures["seed_time"],
            "study_elapsed": f"{elapsed['elapsed_s'] / 60:.0f} minutes on {elapsed['ranks']} ranks"}


def spans(results=RESULTS) -> dict[str, str]:
    text = record(results)
    particles = int(field(r"particles (\d+)", text))
    return ({"main_job": "```\n" + text.rstrip("\n") + "\n```",
             "main_job_particles": f"{particles:,}"} | blade(results) | studies(results))

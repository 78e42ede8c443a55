"""Writing and reading back the CSVs that the scripts under ``benchmarks/`` and
``studies/`` write to ``docs/results/``, and where they are (no psph import)."""

from __future__ import annotations

import csv
from pathlib import Path

CHECKOUT = Path(__file__).resolve().parents[2]  # the repository of this (editable) psph
RESULTS = CHECKOUT / "docs" / "results"
FIGURES = CHECKOUT / "docs" / "figures"


def read_csv(path) -> list[dict]:
    """Rows of ``path`` with numbers as int or float, ``True``/``False`` as bool, an
    empty cell as None, and any other text kept."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    for row in rows:
        for key, text in row.items():
            row[key] = _value(text)
    return rows


def _value(text):
    if text in ("", None):
        return None
    if text in ("True", "False"):
        return text == "True"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def machine() -> dict:
    """The date and this machine's CPU model, for the benchmark CSVs."""
    import datetime

    cpu = "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {"date": datetime.date.today().isoformat(), "cpu": cpu}


def append_rows(path, fields, rows) -> None:
    """Append ``rows`` (dicts with the keys ``fields``) to the CSV ``path``, with a header
    when the file is new. Benchmarks append: a page shows the latest measurement of each
    configuration and keeps the history."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    new = not path.exists()
    with open(path, "a", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        if new:
            writer.writeheader()
        writer.writerows(rows)


def write_rows(path, fields, rows) -> None:
    """Write ``rows`` to the CSV ``path`` afresh (results of a study, not a history)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)


def job_walls(series) -> list:
    """The ``wall_time`` of a run's diagnostics rows (``series``: dicts), one array a job:
    each row's is the time since that job's loop began, at the end of the step, so it
    starts again at a ``--restart``."""
    import numpy as np

    wall = np.array([float(r["wall_time"]) for r in series])
    return np.split(wall, np.flatnonzero(np.diff(wall) < 0) + 1)

"""Reading back the CSVs the study scripts under ``run/`` write (no psph import)."""

from __future__ import annotations

import csv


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

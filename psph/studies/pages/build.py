"""The docs builder: every generated page, span and figure, from ``docs/results/``.

Two kinds of page:

- **whole pages** (``docs/performance.md``, ``accuracy-vs-cost.md``, ``physics-models.md``,
  ``laser-study.md``, ``gaussian-pulse.md``, ``laser-sensitivity.md``, ``long-runs.md``,
  ``laser-verification.md``): a module's ``page()`` writes all of it;
- **pages with spans** (``README.md``, ``docs/numerics.md``, ``docs/laser-model.md``): the
  prose is hand-written and a module's ``spans()`` fills the marked spans
  (:mod:`.spans`).

:func:`check` compares the pages of a checkout with what the generators give and lists
every difference; ``python -m psph.studies.pages --check`` exits 1 on one. Nothing here
runs a simulation: the generators read the committed CSVs and records only. Not built
here: ``docs/figures/long_runs.png`` (from the runs' time series, which are not
committed).
"""

from __future__ import annotations

import importlib
from pathlib import Path

from psph.studies.pages import spans as marked
from psph.studies.results import CHECKOUT

PACKAGE = "psph.studies.pages"
WHOLE = ("performance", "accuracy", "physics", "laser_study", "gaussian_pulse", "sensitivity",
         "long_runs", "laser_verification")  # modules with page() -> str
SPANS = ("readme", "numerics", "laser_model")  # modules with spans() -> {name: text}
FIGURES = ("accuracy_plots", "physics", "laser_study", "gaussian_pulse")  # with figures()


def _module(name):
    return importlib.import_module(f"{PACKAGE}.{name}")


def generate() -> tuple[dict[str, str], dict[str, dict[str, str]]]:
    """What the generators give: ``({page: text} of the whole pages, {page: {span: text}}
    of the pages with spans)``, from the committed results."""
    whole = {(m := _module(name)).PAGE: m.page() for name in WHOLE}
    parts = {(m := _module(name)).PAGE: m.spans() for name in SPANS}
    return whole, parts


def check(root: Path = CHECKOUT, generated=None) -> list[str]:
    """Every difference between the pages under ``root`` and their generators (or
    ``generated``, what :func:`generate` gave), one line each; empty when up to date."""
    whole, parts = generate() if generated is None else generated
    problems = []
    for page, want in whole.items():
        have = (Path(root) / page).read_text()
        if have != want:
            problems += [f"{page}: {line}" for line in _changed_lines(have, want)]
    for page, values in parts.items():
        text = (Path(root) / page).read_text()
        problems += [f"{page}: {line}" for line in marked.differences(text, values)]
    return problems


def _changed_lines(have: str, want: str, most: int = 5) -> list[str]:
    import difflib

    diff = [d for d in difflib.unified_diff(have.splitlines(), want.splitlines(), lineterm="",
                                            n=0) if d[:1] in "+-" and d[:3] not in ("+++", "---")]
    lines = [f"page {d[1:]!r}" if d[0] == "-" else f"generator {d[1:]!r}" for d in diff[:most]]
    return lines + ([f"... {len(diff) - most} more changed lines"] if len(diff) > most else [])


def build(root: Path = CHECKOUT, figures: Path | None = None) -> list[str]:
    """Write every generated page under ``root`` that differs, and, into the folder
    ``figures`` where given, every figure; the pages written."""
    whole, parts = generate()
    texts = dict(whole)
    for page, values in parts.items():
        texts[page] = marked.fill((Path(root) / page).read_text(), values)
    written = []
    for page, text in texts.items():
        target = Path(root) / page
        old = target.read_text() if target.exists() else None
        if old != text:
            target.write_text(text)
            written.append(page)
    if figures is not None:
        for name in FIGURES:
            _module(name).figures(Path(figures))
    return written

"""The table of growing modes in ``docs/numerics.md``, from ``docs/results/hard_spectra.csv``
(``studies/hard_spectra.py --half-width 5 --csv docs/results/hard_spectra.csv``): the
operators whose raw form has an eigenvalue with a positive real part, with their shipped
treatment."""

from __future__ import annotations

from psph.studies.results import RESULTS, read_csv

PAGE = "docs/numerics.md"
GROWS = 1e-8  # a rightmost real part above this fraction of the spectral radius grows


def treatment(r) -> str:
    what = []
    if r["one_sided_rows"]:
        what.append(f"PSE on {r['one_sided_rows']} one-sided rows")
    if r["blend"]:
        what.append(f"{r['blend']:g} {r['blend_scheme']}")
    return ", ".join(what) or "none"


def row(r) -> str:
    depth = "-" if r["raw_depth_dx"] is None else f"{r['raw_depth_dx']:.2f}"
    return (f"| {r['kernel']} | {r['h_over_dx']} | {r['scheme']} | {r['raw_max_re']:+.2e} | "
            f"{depth} | {r['shipped_max_re']:+.2e} | {treatment(r)} |")


def spans(results=RESULTS) -> dict[str, str]:
    rows = [r for r in read_csv(results / "hard_spectra.csv") if r["raw_max_re"] > GROWS]
    table = ["| kernel | h/dx | scheme | raw: max Re(lambda) / radius | raw: depth of the mode "
             "(dx) | shipped: max Re(lambda) / radius | shipped treatment |",
             "|---|---|---|---|---|---|---|"] + [row(r) for r in rows]
    return {"hard_spectra": "\n".join(table)}

"""The stability figures of ``docs/laser-model.md`` ("Stability", and the open choices'
table), from ``docs/results/stability_figures.json`` (``studies/stability_figures.py``):
the stable-step estimates of the study's operators against ARPACK, the lattice symbols
and their PSE blend, the rightmost eigenvalues of the 27k sheet and RKC's stages."""

from __future__ import annotations

import json
import math

from psph.studies.pages.text import names, sci, span_of
from psph.studies.results import RESULTS

RESULT = "stability_figures.json"
SEED_CHI = 0.25  # the seed's chi (its eq. 4), every scene's default


def record(results=RESULTS) -> dict:
    return json.loads((results / RESULT).read_text())


def _pick(rows, **key):
    (row,) = [r for r in rows if all(r[k] == v for k, v in key.items())]
    return row


def _h(h) -> str:
    return "dx" if h == 1 else f"{h:g} dx"


def estimates(rec) -> dict[str, str]:
    """Gershgorin and the power method against ARPACK on the 27k operators, the chis of
    the default operator, and where the Gershgorin bound alone would lower the seed's chi."""
    ops = [r for r in rec["27k"] if r["radius"] is not None]
    over = [r["gershgorin_bound"] / r["radius"] for r in ops]
    below = [1.0 - r["power_estimate"] / r["radius"] for r in ops]
    default = _pick(ops, scheme="FMFS", kernel="wendland_quintic", h_over_dx=1.5)
    every = rec["27k"] + rec["203k"]
    low = [r for r in every if r["chi_gershgorin"] < SEED_CHI]
    hs = sorted({r["h_over_dx"] for r in low})
    return {"operators_27k": str(len(ops)),
            "gershgorin_over": span_of(over, ".1f"),
            "power_below": f"{100 * max(below):.1f}",
            "chi_gershgorin_27k": f"{default['chi_gershgorin']:.3f}",
            "chi_arpack_27k": f"{default['chi_arpack']:.3f}",
            "gershgorin_lowered": (f"{len(low)} of its {len(every)} configurations, those "
                                   f"at h = {names([_h(h) for h in hs])} of "
                                   f"{names([r['scheme'] for r in low])}"),
            "gershgorin_lowered_chi": span_of([r["chi_gershgorin"] for r in low], ".3f")}


def symbols(rec) -> dict[str, str]:
    """The growing lattice symbols (``S dx^2``) and the blend's PSE fraction."""
    out = {}
    for scheme, h, name in (("CSPM", 1.25, "cspm_125"), ("CSPM", 1.5, "cspm_15"),
                            ("RKPM", 1.5, "rkpm_15")):
        r = _pick(rec["symbols"], scheme=scheme, kernel="cubic_spline", h_over_dx=h)
        out[f"symbol_{name}"] = f"{r['max_symbol']:+.2f}"
        out[f"theta_{name}"] = f"{r['theta']:.3f}"
    r = _pick(rec["symbols"], scheme="CSPM", kernel="cubic_spline", h_over_dx=1.5)
    out["symbol_cspm_15_where"] = ("at the lattice's checkerboard wavenumber"
                                   if r["where_over_pi"] == [1.0, 1.0, 1.0] else
                                   "at k dx = (" + ", ".join(f"{k:.2f} pi" for k in
                                                             r["where_over_pi"]) + ")")
    return out


def modes(rec) -> dict[str, str]:
    sheet = [r for r in rec["modes"] if r["case"] == "sheet"]
    mirror = [r["rightmost_nonzero"] for r in sheet if r["walls"] == "mirror"]
    grow = [r["rightmost"] for r in sheet if r["walls"] == "one_sided"]
    hole = {r["truncated_rows"]: r for r in rec["modes"] if r["case"] == "hole"}
    return {"slowest_mode": sci(max(mirror)), "one_sided_growth": span_of(grow, "+.1f"),
            "hole_scheme": sci(hole["scheme"]["rightmost_nonzero"]),
            "hole_surface": sci(hole["surface_scheme"]["rightmost_nonzero"])}


def rkc(rec) -> dict[str, str]:
    r = rec["rkc"]
    widest = max(r["interval_over_s2"], key=int)
    return {"rkc_interval": f"{math.floor(100 * r['interval_over_s2'][widest]) / 100:.2f}",
            "rkc_stages": str(r["stages"])}


def spans(results=RESULTS) -> dict[str, str]:
    rec = record(results)
    return estimates(rec) | symbols(rec) | modes(rec) | rkc(rec)

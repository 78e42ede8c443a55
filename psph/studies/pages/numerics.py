"""The generated figures of ``docs/numerics.md``: the table of growing modes, from
``docs/results/hard_spectra.csv`` (``studies/hard_spectra.py --half-width 5 --csv
docs/results/hard_spectra.csv``: the operators whose raw form has an eigenvalue with a
positive real part, with their shipped treatment), and the figures in its prose: BSH's
lattice moments, the blends, RKC's interval and the coupling's spectra
(``stability_figures.json``), the coupling study (``coupling_energy.csv``,
``coupling_spot.csv``) and the 72-run study's residuals."""

from __future__ import annotations

from psph.studies.pages import stability
from psph.studies.pages.text import names, sci, span_of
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
    return {"hard_spectra": "\n".join(table)} | prose(results)


KERNEL_SHORT = {"cubic_spline": "spline", "wendland_quintic": "Wendland"}
KERNEL_NAME = {"cubic_spline": "the cubic spline", "wendland_quintic": "the Wendland kernel"}
CONSISTENCY_H = (1.25, 1.5)  # the h/dx of tests/test_schemes.py's consistency table


def bsh_moments(rec) -> dict[str, str]:
    """BSH's error for quadratics on the lattice (its second-moment deviation), the worst
    cell of the consistency table and the others."""
    rows = sorted((r for r in rec["moments"] if r["h_over_dx"] in CONSISTENCY_H),
                  key=lambda r: -abs(r["deviation"]))
    worst, others = rows[0], rows[1:]
    return {"bsh_worst": (f"BSH with {KERNEL_NAME[worst['kernel']]} at h = "
                          f"{worst['h_over_dx']:g} dx is {100 * abs(worst['deviation']):.3g}% off"),
            "bsh_others": names([f"{_percent(abs(r['deviation']))}% ({KERNEL_SHORT[r['kernel']]}, "
                                 f"{r['h_over_dx']:g})" for r in others])}


def _percent(x) -> str:
    return f"{100 * x:.1f}" if x >= 1e-3 else f"{100 * x:.2f}"


def hard_depths(results) -> dict[str, str]:
    """Where the raw modes of ``hard_spectra.csv`` sit: next to the fixed layer (within
    2 dx) or in the bulk."""
    depths = [r["raw_depth_dx"] for r in read_csv(results / "hard_spectra.csv")
              if r["raw_depth_dx"] is not None]
    return {"depth_faces": span_of([d for d in depths if d < 2], ".1f"),
            "depth_bulk": span_of([d for d in depths if d >= 2], ".0f")}


def couplings(results, rec) -> dict[str, str]:
    energy = read_csv(results / "coupling_energy.csv")
    rows = {r["size"]: r["relative_residual"] for r in energy
            if r["scheme"] == "FMFS" and r["coupling"] == "rows"}
    spot = [r for r in read_csv(results / "coupling_spot.csv")
            if r["scheme"] == "FMFS" and r["coupling"] == "rows"]
    finest = min(spot, key=lambda r: r["dx_um"])
    averaged = ("RKPM", "CSPM", "ICSPM")
    study, seed = ([r["relative_residual"] for r in read_csv(results / name)
                    if r["resolution"] == "27k" and r["scheme"] in averaged]
                   for name in ("laser_study.csv", "laser_study_seed_coupling.csv"))
    pairs = [r["rightmost"] for r in rec["couplings"] if r["coupling"] == "pairs"]
    (grows,) = [r["rightmost"] for r in rec["couplings"] if r["coupling"] == "average"]
    return {"rows_residual_27k": sci(rows["27k"]), "rows_residual_1600k": sci(rows["1600k"]),
            "spot_stall": f"{100 * finest['error']:.0f}",
            "pairs_growth": span_of(pairs, lambda v: "+" + sci(v)),
            "average_residual": span_of(study, sci), "own_residual": span_of(seed, sci),
            "average_grows": "+" + sci(grows)}


def face_images(results) -> dict[str, str]:
    """The flat plate's and the Gaussian spot's errors and orders from ``verify.json``, with
    the top face's flux images."""
    import json

    from psph.studies.convergence import observed_order

    rows = json.loads((results / "verify.json").read_text())
    out = {}
    for case, key, ordered in (("flat_plate_erfc", "fi_fp", True),
                               ("gaussian_spot_semi_infinite", "fi_spot", True),
                               ("held_face_erfc", "fi_held", True),
                               ("flat_plate_cut_erfc", "fi_cut", True),
                               ("curved_flux_sphere_temperature", "fi_sphere", False)):
        mine = [r for r in rows if r["case"] == case]
        out[key] = ", ".join(sci(r["error"]) for r in mine)
        if ordered:  # the sphere's case claims no order
            orders = [observed_order([a["dx"], b["dx"]], [a["error"], b["error"]], limit=0)
                      for a, b in zip(mine, mine[1:])]
            out[key + "_order"] = span_of(orders, ".2f")
    return out


def held_spectra(results) -> dict[str, str]:
    """The largest real part over the radius with the held face's even and odd images,
    over every scheme, kernel and h (``held_spectra.csv``)."""
    rows = read_csv(results / "held_spectra.csv")
    out = {"held_even": span_of([r["even_max_re"] for r in rows], lambda v: sci(v)),
           "held_odd": span_of([r["odd_max_re"] for r in rows], lambda v: sci(v)),
           "held_configs": str(len(rows))}
    if rows and "long_max" in rows[0]:  # the long runs of the odd operators
        out.update(held_long_steps=span_of([r["long_steps"] for r in rows], lambda v: f"{int(v):,}"),
                   held_long_max=f"{max(r['long_max'] for r in rows):.15g}",
                   held_long_end=span_of([r["long_end"] for r in rows], lambda v: sci(v)))
    return out


def prose(results=RESULTS) -> dict[str, str]:
    rec = stability.record(results)
    thetas = [r["theta"] for r in rec["symbols"] if r["theta"] > 0]
    return (bsh_moments(rec) | hard_depths(results) | couplings(results, rec)
            | face_images(results) | held_spectra(results)
            | {"theta_range": span_of(thetas, ".3f"),
               "rkc_interval": stability.rkc(rec)["rkc_interval"]})

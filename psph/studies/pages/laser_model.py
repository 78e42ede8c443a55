"""The figures in ``docs/laser-model.md``'s prose, from the committed results: the 72-run
study (``laser_study.csv``, its penetration series ``laser_penetration.csv``, and
``laser_study_seed_coupling.csv`` from before the energy-exact coupling), the sensitivity
study (``laser_sensitivity.csv``), the integrator sweep (``accuracy_cost_laser.csv``), the
large runs (``bench_laser.csv``), the verification cases (``laser_verification.json``,
:func:`.laser_verification.prose`), the stability figures (``stability_figures.json``,
:mod:`.stability`), the main job's record, and the closed forms of
:func:`psph.studies.convergence.melt_front` with the ``laser_27k`` scene's constants."""

from __future__ import annotations

import statistics
import tomllib
from math import pi

import numpy as np

from psph.studies.convergence import melt_front
from psph.studies.pages import laser_verification, stability
from psph.studies.pages.records import field, record
from psph.studies.pages.text import sci, span_of
from psph.studies.results import CHECKOUT, RESULTS, read_csv

PAGE = "docs/laser-model.md"
KERNELS = {"wendland_quintic": "the Wendland kernel", "cubic_spline": "the cubic spline"}
DEFAULT = {"scheme": "FMFS", "kernel": "wendland_quintic", "h_over_dx": 1.5}


def pick(rows, **key):
    """The one row of ``rows`` with ``key``'s values."""
    found = [r for r in rows if all(r[k] == v for k, v in key.items())]
    if len(found) != 1:
        raise ValueError(f"{len(found)} rows with {key}")
    return found[0]


def h_text(h) -> str:
    return "dx" if h == 1 else f"{h:g} dx"


def _key(r) -> dict:
    return {k: r[k] for k in ("resolution", "kernel", "scheme", "h_over_dx")}


def study(results) -> dict[str, str]:
    rows = read_csv(results / "laser_study.csv")
    old = read_csv(results / "laser_study_seed_coupling.csv")
    by = {res: [r for r in rows if r["resolution"] == res] for res in ("27k", "203k")}
    out = {"study_valid": ("all valid" if all(r["valid"] for r in rows)
                           else f"{sum(bool(r['valid']) for r in rows)} of {len(rows)} valid"),
           "study_seed_valid": str(sum(r["seed_removed_volume_pct"] is not None for r in rows)),
           "study_time_27k": span_of([r["time_total"] for r in by["27k"]], ".1f"),
           "study_time_203k": span_of([r["time_total"] for r in by["203k"]], ".0f")}
    chis = {r["chi"] for r in rows}
    out["study_chi"] = (f"every one at the seed's chi = {chis.pop():g}" if len(chis) == 1
                        else "chi lowered to the stability limit where needed")
    # the outlier: the configuration farthest from its resolution's median at 203k
    median = statistics.median(r["removed_volume_pct"] for r in by["203k"])
    far = max(by["203k"], key=lambda r: abs(r["removed_volume_pct"] - median))
    same = {k: far[k] for k in ("kernel", "scheme", "h_over_dx")}
    out["outlier"] = f"{far['scheme']} with {KERNELS[far['kernel']]} at h = {h_text(far['h_over_dx'])}"
    for res, mine in by.items():
        vol = [r["removed_volume_pct"] for r in mine]
        rest = [r["removed_volume_pct"] for r in mine if any(r[k] != v for k, v in same.items())]
        here = pick(mine, **same)
        before = pick(old, **_key(here))
        default = pick(mine, **DEFAULT)
        out |= {f"spread_{res}": span_of(vol, ".1f"), f"spread_{res}_rest": span_of(rest, ".1f"),
                f"outlier_{res}": f"{here['removed_volume_pct']:.1f}",
                f"outlier_{res}_rows": f"{before['removed_volume_pct']:.1f}",
                f"outlier_{res}_residual": f"{before['relative_residual']:.2f}",
                f"default_{res}": f"{default['removed_volume_pct']:.1f}",
                f"seed_default_{res}": f"{default['seed_removed_volume_pct']:.1f}"}
    d27, d203 = pick(by["27k"], **DEFAULT), pick(by["203k"], **DEFAULT)
    out["penetration_27k"] = f"{d27['penetration_time'] * 1e6:.0f}"
    out["penetration_203k"] = ("is lost at 203k" if not d203["full_penetration"] else
                               f"comes at {d203['penetration_time'] * 1e6:.0f} us at 203k")
    out["residual_203k"] = sci(d203["relative_residual"])
    seeds = [r["seed_removed_volume_pct"] for r in rows if r["seed_removed_volume_pct"]]
    out["seed_spread"] = span_of(seeds, ".0f")
    out["seed_time"] = f"{round(sum(r['seed_runtime'] for r in rows), -3):,.0f}"
    low = min(rows, key=lambda r: r["chi_stable"])
    out["chi_lowest"] = (f"{low['chi_stable']:.3f}, is {low['scheme']}'s with "
                         f"{KERNELS[low['kernel']]} at h = {h_text(low['h_over_dx'])} on "
                         f"{low['resolution']}")
    return out


def layer_steps(results) -> str:
    """Steps per lattice layer of the removal front at 27k (default configuration): the
    slope of the penetration depth against the step while the front moves."""
    rows = [r for r in read_csv(results / "laser_penetration.csv")
            if {k: r[k] for k in DEFAULT} == DEFAULT and r["resolution"] == "27k"]
    t, d = (np.array([r[k] for r in rows]) for k in ("time", "penetration_depth"))
    moving = (d > 0) & (d < d.max())
    step, dx = t[1] - t[0], scene("laser_27k")["domain"]["dx"]
    slope = np.polyfit(t[moving] / step, d[moving] / dx, 1)[0]  # layers a step
    return f"{1 / slope:.1f}"


ONE_CHOICE = ("effects.laser.profile=normalised", "effects.laser.normal_factor=none",
              "effects.laser.absorbers=all_surface")  # the choices that set the absorbed power


def sensitivity(results) -> dict[str, str]:
    rows = read_csv(results / "laser_sensitivity.csv")
    r = pick(rows, overrides="effects.laser.profile=normalised effects.laser.normal_factor=none")
    base = rows[0]
    factors = [pick(rows, overrides=o)[f"removed_{res}"] / base[f"removed_{res}"]
               for o in ONE_CHOICE for res in ("27k", "203k")]
    return {"sensitivity_factors": span_of(factors, ".1f"),"consistent_27k": f"{r['removed_27k']:.1f}",
            "consistent_203k": f"{r['removed_203k']:.1f}",
            "consistent_penetration": f"{r['penetration_time_27k'] * 1e6:.0f} and "
                                      f"{r['penetration_time_203k'] * 1e6:.0f}"}


def integrators(results) -> dict[str, str]:
    rows = read_csv(results / "accuracy_cost_laser.csv")
    base = {"resolution": "27k", **DEFAULT}
    rkc = pick(rows, **base, integrator="rkc", chi=2.0)
    euler = pick(rows, **base, integrator="euler", chi=0.25, sweep=0)
    return {"rkc_steps": str(rkc["steps"]), "rkc_removed": f"{rkc['removed_volume_pct']:.1f}",
            "euler_removed": f"{euler['removed_volume_pct']:.1f}"}


def large_runs(results) -> dict[str, str]:
    rows = read_csv(results / "bench_laser.csv")
    latest = {r["run"]: r for r in rows}
    big, mid = latest["1.6M with snapshots"], latest["203k"]
    return {"removed_1600k": f"{big['removed_volume_pct']:.1f}",
            "depth_1600k": f"{big['penetration_depth_um']:.0f}",
            "depth_203k": f"{mid['penetration_depth_um']:.0f}"}


def scene(name: str) -> dict:
    """The built-in scene ``name`` as its TOML reads."""
    return tomllib.loads((CHECKOUT / "psph" / "scenes" / f"{name}.toml").read_text())


def closed_forms() -> dict[str, str]:
    constants = scene("laser_27k")
    m, laser = constants["material"], constants["effects"]["laser"]
    peak = laser["absorptivity"] * laser["power"] / (pi * laser["beam_radius"] ** 2)
    f = melt_front(peak, m["density"], m["heat_capacity"], m["conductivity"],
                   m["melting_temperature"], m["initial_temperature"])
    length = f["conduction_length"]
    return {"conduction_length": f"{length / 1e-6:.1f}e-6", "ratio_5um": f"{length / 5e-6:.2f}",
            "ratio_2.5um": f"{length / 2.5e-6:.2f}", "front_velocity": f"{f['velocity']:.1f}",
            "layer": f"{f['layer'] * 1e6:.1f}"}


def spans(results=RESULTS) -> dict[str, str]:
    main = {"chi_power_27k": field(r"stable up to ([\d.]+)", record(results))}
    return (study(results) | sensitivity(results) | integrators(results) | large_runs(results)
            | closed_forms() | main | {"layer_steps": layer_steps(results)}
            | laser_verification.prose(results) | stability.spans(results))

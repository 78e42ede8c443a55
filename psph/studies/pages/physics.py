"""``docs/physics-models.md`` (and its figure) from the CSVs and JSON of the runs:

    source run/env.sh
    mpirun -n 2 .venv/bin/python -m psph verify --json docs/results/verify.json   # 2 min
    mpirun -n 2 .venv/bin/python studies/coupling_study.py                        # 25 min
    mpirun -n 2 .venv/bin/python studies/physics_study.py                         # 25 min
    mpirun -n 2 .venv/bin/python studies/physics_study.py --models melt,vaporisation \
        --set effects.removal.excess=neighbours --tag excess_neighbours \
        --window-from docs/results/physics_convergence.csv                        # 15 min
    .venv/bin/python benchmarks/bench_physics.py --large                          # 10 min
    .venv/bin/python -m psph.studies.pages                                        # seconds

Reads ``docs/results/{verify.json, coupling_spot.csv, coupling_energy.csv,
physics_convergence.csv, physics_depth.csv, bench_physics.csv}`` (and
``physics_convergence_excess_neighbours.csv`` where it was run) and the material files
``psph/materials/*.toml``; imports no MPI.
"""

from __future__ import annotations

import json
import math
import tomllib

from psph.studies.convergence import halving_orders, orders_along, power_law
from psph.studies.results import CHECKOUT, FIGURES, RESULTS, read_csv
from psph.studies.seed import SEED

PAGE = "docs/physics-models.md"
SIZES = ("27k", "203k", "672k", "1600k")


def fmt(x, spec=".3g"):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return format(x, spec)


def materials_section():
    out = ["## Material data", "",
           "Built-in materials are data files (`psph/materials/NAME.toml`), named by "
           "`[material] name = \"NAME\"`; keys given in the scene override the file. The "
           "seed's scenes name none: their constants (seed table 2) stay the default. Values "
           "marked \"not verified in the stored text\" in a source are the best-known "
           "literature values that the sources available to this project did not show "
           "directly.", ""]
    for path in sorted((CHECKOUT / "psph" / "materials").glob("*.toml")):
        data = tomllib.loads(path.read_text())
        m, src = data["material"], data["sources"]
        out += [f"### `{path.stem}`", "", "| key | value | source |", "|---|---|---|"]
        for key, value in m.items():
            if key == "initial_temperature":
                continue
            shown = (f"{len(value)} points, {value[0][0]:g} to {value[-1][0]:g} K"
                     if isinstance(value, list) else f"{value:g}")
            out.append(f"| {key} | {shown} | {src.get(key, '-')} |")
        out.append("")
    return out


def coupling_section():
    out = ["## 1. Energy-exact coupling of row schemes", "",
           "`numerics.coupling = \"auto\"` (the default) gives every pair of rows that use "
           "different schemes one shared conductance, the pair scheme's weight (PSE for the "
           "default FMFS/PSE; `psph/numerics/coupling.py`), so `sum_i V_i lap T_i = 0` for every "
           "field: the pair contributions cancel. It is kept on every rank (the rows' sets "
           "travel through the halo) and through removal (the rows that list a particle "
           "that changed set are re-coupled after every step) and restart (bit for bit). "
           "RKPM, CSPM and ICSPM, whose own weights are not symmetric where a support is "
           "cut, get the averaged conductances instead (`\"average\"`): every pair takes "
           "`V_i w_ij = V_j w_ji = (V_i w_ij^own + V_j w_ji^own) / 2`, the ghosts' own "
           "conductances sent by their owners; the PSE weight on their cross pairs would "
           "grow modes, the averaged ones do not (`tests/test_hard_spectra.py`; the one "
           "exception measured, RKPM with the cubic spline at h = 1.25 dx and one-sided "
           "walls, keeps its rows' own weights). The residual of every scheme, kernel and "
           "h/dx at 27k and 203k is in the 72-run study ([laser-study.md](laser-study.md)).",
           ""]
    energy = RESULTS / "coupling_energy.csv"
    if energy.exists():
        rows = read_csv(energy)
        out += ["### Energy residual of the drilling scenes (PSE on the surface rows, "
                "removal on)", "",
                "| interior scheme | particles | coupling | relative residual | removed volume "
                "(%) | depth (um) | loop (s) |", "|---|---|---|---|---|---|---|"]
        for r in rows:
            out.append(f"| {r.get('scheme', 'FMFS')} | {r['particles']:,} | {r['resolved']} | "
                       f"{r['relative_residual']:.2e} "
                       f"| {r['removed_volume_pct']:.2f} | {r['penetration_depth_um']:.2f} | "
                       f"{r['loop_s']:.1f} |")
        out += ["", "`studies/coupling_study.py --parts energy`, 2 ranks.", ""]
    spot = RESULTS / "coupling_spot.csv"
    if spot.exists():
        rows = read_csv(spot)
        out += ["### Surface temperature under a Gaussian flux (intact face, removal off)", "",
                "The seed's beam (`profile = \"normalised\"`, 40 W absorbed) on a 120 x 120 x "
                "60 um block to 20 us, against the semi-infinite solid's centre temperature "
                "`P / (pi^1.5 k a) arctan(2 sqrt(alpha t) / a)`, `a = r_b / sqrt(2)` "
                "(`psph.studies.verification.gaussian_spot`). With each row its own weights "
                "(`rows`, the seed's) energy is made or lost at the face (the residual: FMFS "
                "next to PSE makes it, RKPM next to PSE loses it) and the error stalls or "
                "grows; with the energy-exact couplings (`pairs`, `average`) it converges "
                "(the order column).", "",
                "| scheme | coupling | dx (um) | particles | rise (K) | exact (K) | error | "
                "order | energy residual |", "|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            out.append(f"| {r.get('scheme', 'FMFS')} | {r['resolved']} | {r['dx_um']:g} | "
                       f"{r['particles']:,} | "
                       f"{r['rise_K']:.1f} | {r['exact_K']:.1f} | {r['error']:.4f} | "
                       f"{fmt(r['order'], '.2f')} | {r['relative_residual']:.1e} |")
        out += ["", "`studies/coupling_study.py --parts spot`, 2 ranks.", ""]
    return out


def verify_section():
    path = RESULTS / "verify.json"
    out = ["## 4. `python -m psph verify`", "",
           "Every closed-form case at two or three resolutions; exit status 1 if a row "
           "misses its tolerance (or a case its least order). `--quick` (CI) runs the "
           "coarser resolutions. The tolerances are a few times the errors below.", ""]
    if path.exists():
        rows = json.loads(path.read_text())
        out += ["| case | quantity | dx (um) | error | tolerance | order | ok |",
                "|---|---|---|---|---|---|---|"]
        for r in rows:
            out.append(f"| {r['case']} | {r['quantity']} | {r['dx'] * 1e6:g} | "
                       f"{r['error']:.3g} | {r['tolerance']:.3g} | {fmt(r['order'], '.2f')} "
                       f"| {'yes' if r['ok'] else 'no'} |")
        orders = ", then ".join(f"{r['order']:.2f}" for r in rows
                                if r["case"] == "sphere_cooling" and r["order"] is not None)
        out += ["", "`mpirun -n 2 .venv/bin/python -m psph verify --json "
                "docs/results/verify.json`.", "",
                "`sphere_cooling` is the curved part (`psph/studies/curved.py`): a sphere of "
                "50 um radius at 1300 K, a primitive part on its bounding lattice, its "
                "surface held at 300 K at R itself, against the series "
                "`theta(0) = 2 sum (-1)^(n+1) exp(-n^2 pi^2 Fo)` at its centre (a node). "
                "It has no mirror planes: its rows near the surface see the odd image of each "
                "neighbour across the tangent plane at its foot (`2 T_s - T_j`; "
                "`effects.fixed_temperature.held_at = \"geometry\"`), its boundary cells "
                "carry the sphere's volume in them, and every row is PSE. It converges at "
                f"second order from one side ({orders}); holding the boundary particles "
                "instead (a layer about 0.44 dx inside R) gave orders from cancelling "
                "errors.", "",
                "The column cases (`held_face_erfc`, `stefan_one_phase`, `steady_ablation`, "
                "`conductivity_slab_kT`; `psph/studies/closed_forms.py`) run PSE in every row: "
                "in a column seven particles wide every row is next to a wall row, and the "
                "coupling of FMFS rows to PSE wall rows would be the error measured.", ""]
    return out


def ladder(rows, extra, model):
    """The model's runs at h = 1.5 dx (27k, 203k, 672k and 1.6M, ``1600k_h1.5``; and 12.5M
    from ``--tag 12500k`` where it was run), coarsest first, and its 1.6M run at the
    seed's h = 1.25 dx (None if absent)."""
    mine = {r["size"]: r for r in rows if r["model"] == model}
    seq = [mine[s] for s in (*SIZES[:3], "1600k_h1.5") if s in mine]
    seq += [r for r in extra if r["model"] == model]
    return sorted(seq, key=lambda r: -r["dx_um"]), mine.get("1600k")


def size_name(size) -> str:
    """A run's size as the text says it (``1600k_h1.5`` is the 1.6M run at h = 1.5 dx)."""
    return {"1600k": "1.6M", "1600k_h1.5": "1.6M", "12500k": "12.5M"}.get(size, size)


def convergence_section():
    path = RESULTS / "physics_convergence.csv"
    finest = (RESULTS / "physics_convergence_12500k.csv").exists()
    out = ["## 3. Convergence of the drilling result", "",
           "The seed's case at its four resolutions (`studies/physics_study.py`), all at "
           "h = 1.5 dx"
           + (", and for vaporisation a fifth, 12.5M particles at dx = 0.625 um "
              "(`drilling_12500k`, run apart and read with `--from-run`; issue 13)"
              if finest else "")
           + " (the 1.6M "
           "runs once more at the seed's h = 1.25 dx, as `laser_1600k`: the last row of each "
           "table, outside the sequence). The drilling scene's beam carries a_L P_L: "
           "`profile = \"normalised\"`, the flux per projected area, integrated over each "
           "column (issue 22). The front velocity is the "
           "slope of the mean removed depth within 12.5 um of the axis against time, fitted "
           "over 20% to 80% of the smallest final depth of the model's runs (the same "
           "depths at every resolution; it moves by a particle's volume over tens of "
           "columns, not by a whole dx). Orders of the front velocity: **ratio 2**, the "
           "three-grid order `log2(d12 / d23)` of dx = 5, 2.5 and 1.25 um (27k, 203k, "
           "1.6M)" + (", and of 2.5, 1.25 and 0.625 um where 12.5M was run" if finest else "")
           + "; **successive**, that of each three successive resolutions (unequal "
           "ratios; a dash where the differences change sign or shrink more slowly than any "
           "positive power of dx allows); **fit**, the least-squares `v = v_inf + C dx^p` "
           "over them all. The change is relative to the finer run. The loop column is "
           "each run's own time on a shared machine (runs beside it slow it down); what "
           "each model costs, side by side, is in the cost section.", ""]
    if not path.exists():
        return out
    rows = read_csv(path)
    extra = [r for tag in ("12500k",) if (RESULTS / f"physics_convergence_{tag}.csv").exists()
             for r in read_csv(RESULTS / f"physics_convergence_{tag}.csv")]
    models = list(dict.fromkeys(r["model"] for r in rows))
    for model in models:
        seq, seed_h = ladder(rows, extra, model)
        dxs = [r["dx_um"] for r in seq]
        v = [r["velocity_m_s"] for r in seq]
        vol = [r["removed_volume_pct"] for r in seq]
        complete = len(seq) >= 4 and None not in v
        succ = orders_along(dxs, v, points=3) if complete else []
        ratio2 = halving_orders(dxs, v) if complete else []
        fit = power_law(dxs, v) if complete else None
        p, v_inf = (fit.order, fit.limit) if fit else (None, None)
        out += [f"### {model}", "",
                "| particles | dx (um) | h/dx | front velocity (m/s) | change | order "
                "(successive) | removed volume at 150 us (%) | change | mean depth (um) | "
                "axis depth (um) | residual | loop (s) |",
                "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for k, r in enumerate(seq + ([seed_h] if seed_h else [])):
            inside = k < len(seq)
            dv = (v[k] - v[k - 1]) / v[k] if inside and k and v[k] and v[k - 1] else None
            dvol = (vol[k] - vol[k - 1]) / vol[k] if inside and k and vol[k] else None
            o = succ[k - 2] if inside and k >= 2 and len(succ) > k - 2 else None
            out.append(f"| {r['particles']:,} | {r['dx_um']:.3g} | {r['h_over_dx']:g} | "
                       f"{fmt(r['velocity_m_s'], '.4f')} | {fmt(dv, '+.1%')} | "
                       f"{fmt(o, '.2f')} | {r['removed_volume_pct']:.2f} | "
                       f"{fmt(dvol, '+.1%')} | {r['mean_depth_um']:.2f} | "
                       f"{r['depth_um']:.2f} | {r['relative_residual']:.1e} | "
                       f"{r['loop_s']:.1f} |")
        out.append("")
        if complete:
            n = len(v)
            fine = next((r for r in seq if math.isclose(r["dx_um"], 1.25)), seq[-1])
            shrink = all(abs(v[k + 1] - v[k]) < abs(v[k] - v[k - 1]) for k in range(1, n - 1))
            orders = ", ".join(f"{fmt(o, '.2f')} to dx = {d:g} um" for d, o in ratio2)
            fitted = (f"least-squares order {p:.2f} with `v_inf` = {v_inf:.4f} m/s" if shrink
                      else "no least-squares order (the differences do not shrink, so no "
                           "power of dx fits them)")
            out += [f"Front velocity: order {orders} (ratio 2), {fitted}; successive "
                    "differences " + ", ".join(f"{v[k + 1] - v[k]:+.4f}" for k in range(n - 1))
                    + f" m/s ({'shrinking' if shrink else 'not shrinking'}); "
                    f"{size_name(seq[-2]['size'])} against {size_name(seq[-1]['size'])}: "
                    f"{abs(v[-1] - v[-2]) / v[-1]:.1%} in the front velocity, "
                    f"{abs(vol[-1] - vol[-2]) / vol[-1]:.1%} in the removed volume."
                    + (f" At 1.6M, h = 1.25 dx against 1.5 dx: "
                       f"{(seed_h['velocity_m_s'] - fine['velocity_m_s']) / fine['velocity_m_s']:+.1%}"
                       f" in the front velocity."
                       if seed_h else ""), ""]
    seed = SEED[("27k", "wendland_quintic")]["FMFS"][0][2], SEED[("203k", "wendland_quintic")][
        "FMFS"][0][2]
    out += [f"The seed gives its depths against time (its figure 7) as a plot only; its "
            f"tables give the removed volume of this configuration (FMFS, Wendland, h = 1.5 "
            f"dx) as {seed[0]}% at 27k and {seed[1]}% at 203k, with full penetration "
            f"([laser-study.md](laser-study.md) discusses why the seed's own model gives less "
            f"here).", "", "![depth against time](figures/physics_depth.png)", ""]
    return out


def excess_section():
    """The removal excess passed down the beam column (``excess = "down"``, the main
    study) against the neighbours' share (``physics_convergence_excess_neighbours.csv``,
    ``--set effects.removal.excess=neighbours``, fitted over the same depths)."""
    path = RESULTS / "physics_convergence_excess_neighbours.csv"
    if not path.exists():
        return []
    down = {(r["model"], r["size"]): r for r in read_csv(RESULTS / "physics_convergence.csv")}
    rows = read_csv(path)
    out = ["### The removal excess: down the column or to the neighbours", "",
           "A removed particle's excess enthalpy passed on along the beam (`excess = "
           "\"down\"`, the default: the rows above) or in equal parts to its live nearest "
           "neighbours (`\"neighbours\"`, sideways as much as ahead), the same runs "
           "otherwise, the velocity fitted over the same depths (`studies/physics_study.py "
           "--set effects.removal.excess=neighbours --tag excess_neighbours --window-from "
           "docs/results/physics_convergence.csv`). The change is each velocity's against "
           "the next coarser run's; the difference is the two velocities' over the "
           "down run's.", "",
           "| model | particles | dx (um) | velocity, down (m/s) | change | velocity, "
           "neighbours (m/s) | change | difference | removed volume, down / neighbours (%) |",
           "|---|---|---|---|---|---|---|---|---|"]
    for model in dict.fromkeys(r["model"] for r in rows):
        mine = sorted((r for r in rows if r["model"] == model), key=lambda r: -r["dx_um"])
        previous = None
        for r in mine:
            d = down.get((model, r["size"]))
            if d is None:
                continue
            vd, vn = d["velocity_m_s"], r["velocity_m_s"]
            cd = (vd - previous[0]) / vd if previous else None
            cn = (vn - previous[1]) / vn if previous else None
            out.append(f"| {model} | {r['particles']:,} | {r['dx_um']:.3g} | {vd:.4f} | "
                       f"{fmt(cd, '+.1%')} | {vn:.4f} | {fmt(cn, '+.1%')} | "
                       f"{(vn - vd) / vd:+.1%} | {d['removed_volume_pct']:.2f} / "
                       f"{r['removed_volume_pct']:.2f} |")
            previous = (vd, vn)
    return out + [""]


def depth_figure(figures_dir=FIGURES):
    path = RESULTS / "physics_depth.csv"
    if not path.exists():
        return
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = read_csv(path)
    models = list(dict.fromkeys(r["model"] for r in rows))
    finest = RESULTS / "physics_depth_12500k.csv"  # the 12.5M run, made apart
    rows += read_csv(finest) if finest.exists() else []
    fig, axes = plt.subplots(1, len(models), figsize=(4 * len(models), 3.6), sharey=True)
    for ax, model in zip(axes if len(models) > 1 else [axes], models):
        for size in SIZES + ("12500k",):
            mine = [r for r in rows if r["model"] == model and r["size"] == size]
            if mine:
                ax.plot([r["time_us"] for r in mine], [r["mean_depth_um"] for r in mine],
                        label=size_name(size))
        ax.set_title(model)
        ax.set_xlabel("time (us)")
        ax.grid(alpha=0.3)
    (axes[0] if len(models) > 1 else axes).set_ylabel("mean depth near the axis (um)")
    (axes[0] if len(models) > 1 else axes).legend()
    fig.tight_layout()
    figures_dir.mkdir(parents=True, exist_ok=True)
    fig.savefig(figures_dir / "physics_depth.png", dpi=110)


def cost_section():
    path = RESULTS / "bench_physics.csv"
    out = ["## What each model costs", ""]
    if not path.exists():
        return out
    rows = read_csv(path)
    latest = {}
    for r in rows:
        latest[r["run"]] = r
    out += [f"`benchmarks/bench_physics.py --large` ({rows[-1]['cpu']}, {rows[-1]['date']}, 2 ranks, "
            f"whole commands, medians of {rows[0]['repeats']}):", "",
            "| run | particles | steps | wall (s) | loop (s) | conduction (s) | removal (s) | "
            "wall over the 203k default | residual |", "|---|---|---|---|---|---|---|---|---|"]
    default = latest.get("default")
    for r in latest.values():
        same = default is not None and r["particles"] == default["particles"]
        ratio = f"{r['ratio_to_default']:.2f}" if same else "-"
        out.append(f"| {r['run']} | {r['particles']:,} | {r['steps']} | {r['wall']:.1f} | "
                   f"{r['loop']:.1f} | {r['conduction']:.2f} | {r['removal']:.2f} | "
                   f"{ratio} | {r['relative_residual']:.1e} |")
    out.append("")
    return out


MODELS = """## 2. The models

**Enthalpy** (`[effects.enthalpy]`, `psph/physics/thermo.py`). The state of a particle is its
enthalpy in temperature units, `u = T_0 + (H(T) - H(T_0)) / c_ref`, with
`H(T) = int_{T_0}^T c(s) ds + L_f f(T) + L_v [T >= T_v]`; `f` rises linearly from the
solidus to the liquidus (a step when they coincide), `L_v` is taken at the boiling
point. Conduction acts on the Kirchhoff temperature `theta = T_0 + (1/k_ref)
int_{T_0}^T k(s) ds`, so `rho c_ref du/dt = k_ref lap(theta) + sources` is
`rho c(T) dT/dt = div(k(T) grad T)` exactly, and the Laplacian is assembled once.
`T(u)` and `theta(u)` are piecewise linear over breakpoints at every phase limit and
table point (each table interval cut in 256), read in O(1) from a binned index. The
stable step divides by the largest `d theta / d u`, the largest `k / (rho c)` over the
range relative to the reference. Why this method: the enthalpy form conserves energy
exactly through any phase change (no front tracking, no apparent-heat-capacity spike to
resolve in time), and the Kirchhoff form keeps the one assembled operator.

**Removal** (`[effects.removal] model`, `psph/physics/effects/removal.py`):

- `threshold` (the seed's): a particle leaves at `T >= T_m` (through `T(u)` with an
  enthalpy) and takes all its energy;
- `melt`: it leaves once fully molten, `u >= u(T_l)` with all of `L_f`;
- `vaporisation`: it leaves at `u >= u(T_v) + L_v / c_ref`.

For `melt` and `vaporisation` a removed particle carries exactly the threshold's
enthalpy `rho c_ref V (u_remove - T_0)` into the ledger, and what it received above it
within the step goes on (`excess`), so no flux is lost. With `excess = "down"` (the
default) it goes to the live particle below it in its beam column, the direction the
front moves; if that takes the particle past the threshold it goes too and passes its own
excess on, so a fast front moves as many layers in a step as its energy melts, and each
particle's removal time is placed within the step where its energy arrived (at the rate
its column's top took heat in). A column lies on one rank, so the cascade is local; its
molten flags go through the halo. With `"neighbours"` the excess goes in equal parts to
the live nearest neighbours, the newly exposed surface, across ranks (`Halo.accumulate`),
one layer a step. The drilling scene at 5000 W (`studies/hard_cases.py`,
`docs/results/hard_cases.json`) breaks through within the same step's fraction at chi
0.25 and 0.125.

**Faces held at a temperature** (`[effects.fixed_temperature]`): the Dirichlet condition of
the verification cases, with its energy in the ledger. A single held layer on a face of
the mirrored box is a true held face: the rows under it see odd images about it,
`T_j' = 2 T_w - T_j`, instead of the mirror's even ones (which would make it an
insulated face held in one layer); their difference, `2 sum_j' w_ij' (theta_w -
theta_j)` a row, is added in every rate evaluation and booked as a flux through the face
(`held_face_erfc` and `stefan_one_phase` below).

The energy ledger closes to round-off with every model (`tests/test_physics.py`).
"""


def page() -> str:
    out = ["# Physics beyond the seed: models, data, convergence", "",
           "Generated by `python -m psph.studies.pages` from the runs this module's docstring "
           "lists (do not edit by hand); the closed forms are in "
           "`../shared/docs/physics-next.md`.", ""]
    out += coupling_section() + MODELS.splitlines() + [""] + materials_section()
    out += convergence_section() + excess_section() + verify_section() + cost_section()
    return "\n".join(out) + "\n"


def figures(figures_dir=FIGURES) -> None:
    depth_figure(figures_dir)

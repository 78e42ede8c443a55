"""Convergence of the drilling result with the removal models (issue 12, section 3).

    source run/env.sh
    mpirun -n 2 .venv/bin/python studies/physics_study.py              # about 25 minutes
    mpirun -n 2 .venv/bin/python studies/physics_study.py --sizes 27k,203k   # 1 minute
    mpirun -n 2 .venv/bin/python studies/physics_study.py --models melt,vaporisation \
        --set effects.removal.excess=neighbours --tag excess_neighbours \
        --window-from docs/results/physics_convergence.csv       # the excess side by side
    .venv/bin/python studies/physics_study.py --from-run out/drilling_12500k --models vaporisation \
        --sizes 12500k --tag 12500k --window-from docs/results/physics_convergence.csv

The seed's case (100 W, 150 us, r_b = 25 um on a 100 x 200 x 150 um sheet) at the seed's
four resolutions (27k, 203k, 672k, 1.6M particles: dx = 5, 2.5, 1.67, 1.25 um; h = 1.5 dx,
and 1.25 dx at 1.6M as in ``laser_1600k``), with each model:

- ``vaporisation`` and ``melt``: the ``drilling`` scene (SS 316L with latent heats, k(T)
  and c(T) through the enthalpy; a removed particle takes its threshold's enthalpy and
  passes the rest on);
- ``threshold (enthalpy)``: the same material and enthalpy, removed at ``T_m``;
- ``seed``: the seed's own model (``laser_*`` scenes: constant properties, no latent heat,
  removal at ``T_m``): the contrast.

Quantities, which do not jump by whole particles: the **front velocity**, the slope of a
least-squares line through the *mean depth near the axis* against time, and the
**removed volume at 150 us** (percent of the beam cylinder). The mean depth is the
volume removed within :data:`CORE` of the beam axis by time t (from every particle's
removal time) over that disk's area: it moves by a particle's volume over ~20 to 300
columns, not by a whole dx. The fit runs over the same depths at every resolution of a
model: from 20% to 80% of the smallest final depth among them. Writes
``docs/results/physics_convergence.csv`` (a row per model and resolution) and
``docs/results/physics_depth.csv`` (the depth against time); the docs builder (``python -m psph.studies.pages``)
makes the page.
"""

from __future__ import annotations

import argparse
import pathlib

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]

from psph.studies.convergence import front_velocity
from psph.studies.results import job_walls, machine, write_rows

SIZES = {"27k": ("5e-6", "1.5", "laser_27k"), "203k": ("2.5e-6", "1.5", "laser_203k"),
         "672k": ("1.6666666666666667e-6", "1.5", "laser_672k"),
         "1600k": ("1.25e-6", "1.25", "laser_1600k"),
         "1600k_h1.5": ("1.25e-6", "1.5", None)}  # the constant-h/dx row (--tag)
MODELS = ("vaporisation", "melt", "threshold (enthalpy)", "seed")
CORE = 12.5e-6  # m: the disk around the beam axis (r_b / 2) whose mean depth is fitted
WINDOW = (0.2, 0.8)  # of the smallest final mean depth of a model: the fitted depths
FIELDS = ("model", "size", "dx_um", "h_over_dx", "particles", "steps", "velocity_m_s",
          "fit_points", "fit_from_um", "fit_to_um", "mean_depth_um", "removed_volume_pct",
          "depth_um", "penetration_time_us", "relative_residual", "loop_s", "date", "cpu")


def configuration(model, size, overrides=()):
    import psph

    dx, h, seed_scene = SIZES[size]
    if model == "seed":  # the seed's scene of that size, or its 1.6M one at this h/dx
        return psph.load(seed_scene or "laser_1600k",
                         ['output.dir=""', f"numerics.h_over_dx={h}", *overrides]).config
    removal = "threshold" if model.startswith("threshold") else model
    return psph.load("drilling", ['output.dir=""', f"domain.dx={dx}", f"numerics.h_over_dx={h}",
                                  f"effects.removal.model={removal}", *overrides]).config


def mean_depth(fields, times, cfg):
    """The removed volume within :data:`CORE` of the beam axis by each of ``times`` over
    the disk's area (the top face's cells within it)."""
    d = cfg.domain
    laser = cfg.effects.laser
    x = fields["position"][:, 0] - (d.lx / 2 + laser.offset_x)
    y = fields["position"][:, 1] - (d.ly / 2 + laser.offset_y)
    core = x * x + y * y < CORE * CORE
    top = np.isclose(fields["position"][:, 2], d.lz)
    area = float(np.sum(fields["volume"][core & top])) / (d.dx / 2)  # top cells are half
    when = fields["removed_time"][core]
    volume = fields["volume"][core]
    gone = np.isfinite(when)
    order = np.argsort(when[gone])
    cumulative = np.concatenate([[0.0], np.cumsum(volume[gone][order])])
    index = np.searchsorted(when[gone][order], np.asarray(times), side="right")
    return cumulative[index] / area


def from_run(out_dir, model, size, window):
    """The row of a run made apart (``python -m psph ... --out DIR``, perhaps over several
    jobs with ``--restart``), finished or not: its fields at the end, or its particles'
    removal times at its latest checkpoint, with the series up to there."""
    import csv
    import json

    from psph.config.scene import from_data

    out = pathlib.Path(out_dir)
    cfg = from_data(json.loads((out / "scene.json").read_text())).config
    series = list(csv.DictReader(open(out / "diagnostics.csv")))
    if (out / "fields.npz").exists() and (out / "summary.json").exists():
        fields = dict(np.load(out / "fields.npz"))
        s = json.loads((out / "summary.json").read_text())
        steps = s["steps"]
    else:
        base = out / "checkpoints"
        step_dir = base / (base / "latest").read_text().strip()
        state = json.loads((step_dir / "state.json").read_text())
        parts = [np.load(f) for f in sorted(step_dir.glob("rank_*.npz"))]
        gid = np.concatenate([p["simulation.gid"] for p in parts])
        lattice = cfg.domain.lattice()
        volume = (lattice.cell_volumes(gid) if cfg.numerics.volumes == "cell"
                  else np.full(gid.size, lattice.particle_volume))
        fields = {"position": np.asarray(lattice.lo) + lattice.indices(gid) * lattice.dx,
                  "volume": volume,
                  "removed_time": np.concatenate([p["effect.removal.removed_time"]
                                                  for p in parts])}
        steps = state["step"]
        series = series[:steps]
        s = {"particles": int(gid.size), "removed_volume_pct": float(
            series[-1]["removed_volume_pct"]), "penetration_depth": float(
            series[-1]["penetration_depth"]), "penetration_time": float("nan"),
            "energy": {"relative_residual": float(series[-1]["relative_residual"])}}
    t = np.array([float(r["time"]) for r in series])
    loop = float(sum(job[-1] for job in job_walls(series)))  # every job's loop
    d = mean_depth(fields, t, cfg)
    velocity, points = front_velocity(t, d, *window)
    return {"model": model, "size": size, "dx_um": cfg.domain.dx * 1e6,
            "h_over_dx": cfg.numerics.h_over_dx, "particles": s["particles"], "steps": steps,
            "velocity_m_s": velocity, "fit_points": points, "fit_from_um": window[0] * 1e6,
            "fit_to_um": window[1] * 1e6, "mean_depth_um": d[-1] * 1e6,
            "removed_volume_pct": float(s["removed_volume_pct"]),
            "depth_um": s["penetration_depth"] * 1e6,
            "penetration_time_us": s["penetration_time"] * 1e6,
            "relative_residual": s["energy"]["relative_residual"], "loop_s": loop,
            **machine()}, [{"model": model, "size": size, "time_us": ti * 1e6,
                            "mean_depth_um": di * 1e6,
                            "axis_depth_um": float(r["penetration_depth"]) * 1e6}
                           for ti, di, r in zip(t, d, series)]


def main():
    from psph.cases import run as run_case
    from psph.parallel import world

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default=",".join(SIZES))
    parser.add_argument("--models", default=",".join(MODELS))
    parser.add_argument("--tag", default="", help="write physics_convergence_TAG.csv etc.")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="an override of every run's scene (with --tag: a variant)")
    parser.add_argument("--window", default="", help="FROM,TO in um: the fitted depths "
                        "(default: 20%% to 80%% of the smallest final depth of the runs)")
    parser.add_argument("--window-from", default="", help="a physics_convergence CSV: "
                        "fit each model over that file's depths (for a row added later)")
    parser.add_argument("--from-run", default="", help="an output directory of a run made "
                        "apart (with --models MODEL --sizes SIZE --window-from FILE): its row")
    args = parser.parse_args()
    windows = {}
    if args.window_from:
        import csv
        windows = {r["model"]: (float(r["fit_from_um"]) * 1e-6, float(r["fit_to_um"]) * 1e-6)
                   for r in csv.DictReader(open(args.window_from))}
    if args.from_run:
        row, depth = from_run(args.from_run, args.models, args.sizes, windows[args.models])
        print({k: row[k] for k in FIELDS[:13]})
        results = ROOT / "docs" / "results"
        tag = f"_{args.tag}" if args.tag else ""
        write_rows(results / f"physics_convergence{tag}.csv", FIELDS, [row])
        write_rows(results / f"physics_depth{tag}.csv",
                   ("model", "size", "time_us", "mean_depth_um", "axis_depth_um"), depth)
        return
    comm = world()
    rows, depth_rows = [], []
    for model in args.models.split(","):
        runs = []
        for size in args.sizes.split(","):
            cfg = configuration(model, size, args.set)
            result = run_case(cfg, comm, keep_fields=True)
            s, series = result["summary"], result["series"]
            t = np.array([r["time"] for r in series])
            d = mean_depth(result["fields"], t, cfg) if comm.is_root else None
            runs.append((size, cfg, s, t, d, [r["penetration_depth"] for r in series]))
            result = None
            if comm.is_root:
                print(model, size, f"final mean depth {d[-1] * 1e6:.2f} um, loop "
                      f"{s['time']['loop']:.1f} s", flush=True)
        if not comm.is_root:
            continue
        final = min(run[4][-1] for run in runs)
        lo, hi = WINDOW[0] * final, WINDOW[1] * final
        if args.window:
            lo, hi = (float(x) * 1e-6 for x in args.window.split(","))
        lo, hi = windows.get(model, (lo, hi))
        for size, cfg, s, t, d, axis in runs:
            velocity, points = front_velocity(t, d, lo, hi)
            rows.append({"model": model, "size": size, "dx_um": cfg.domain.dx * 1e6,
                         "h_over_dx": cfg.numerics.h_over_dx, "particles": s["particles"],
                         "steps": s["steps"], "velocity_m_s": velocity, "fit_points": points,
                         "fit_from_um": lo * 1e6, "fit_to_um": hi * 1e6,
                         "mean_depth_um": d[-1] * 1e6,
                         "removed_volume_pct": float(s["removed_volume_pct"]),
                         "depth_um": s["penetration_depth"] * 1e6,
                         "penetration_time_us": s["penetration_time"] * 1e6,
                         "relative_residual": s["energy"]["relative_residual"],
                         "loop_s": s["time"]["loop"], **machine()})
            depth_rows += [{"model": model, "size": size, "time_us": ti * 1e6,
                            "mean_depth_um": di * 1e6, "axis_depth_um": ai * 1e6}
                           for ti, di, ai in zip(t, d, axis)]
            print({k: rows[-1][k] for k in FIELDS[:13]}, flush=True)
    if comm.is_root:
        results = ROOT / "docs" / "results"
        tag = f"_{args.tag}" if args.tag else ""
        write_rows(results / f"physics_convergence{tag}.csv", FIELDS, rows)
        write_rows(results / f"physics_depth{tag}.csv",
                   ("model", "size", "time_us", "mean_depth_um", "axis_depth_um"), depth_rows)


if __name__ == "__main__":
    main()

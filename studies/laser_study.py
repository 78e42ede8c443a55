"""The seed's 72-configuration laser-drilling study (section 4.2, tables 3 to 6).

6 schemes x 2 kernels x h/dx in {1, 1.25, 1.5} x {27k, 203k particles}, the scenes
``laser_27k`` and ``laser_203k`` (seed table 2, 150 us pulse), through the Python API.
chi = 0.25 as in the seed, lowered to the proven stability limit where the operator
needs it (``numerics.auto_chi``; the chi used is in the tables). Writes

- ``docs/results/laser_study.csv``: every configuration (removed volume, penetration,
  validity checks, energy residual, chi, steps, wall times, the seed's values);
- ``docs/results/laser_penetration.csv``: penetration depth against time, every run;
- ``docs/figures/laser_penetration.png``: depth against time for the six schemes at
  both resolutions (Wendland, h = 1.5 dx; like seed figure 7);
- ``docs/figures/laser_removed_volume.png``: removed volume per scheme (like figure 6);
- ``docs/laser-study.md``: tables laid out like seed tables 3 to 6, ours beside the seed's.

    source run/env.sh
    mpirun -n 2 .venv/bin/python studies/laser_study.py          # about 10 minutes
    mpirun -n 2 .venv/bin/python studies/laser_study.py --only 27k
"""

from __future__ import annotations

import argparse
import csv
import pathlib
import sys
import time

import psph
from psph.parallel import world
from psph.numerics.schemes import SCHEMES
from psph.studies.validity import validity
from psph.studies.seed import SEED

ROOT = pathlib.Path(__file__).resolve().parent.parent
KERNELS = ("cubic_spline", "wendland_quintic")
H_OVER_DX = (1.0, 1.25, 1.5)
RESOLUTIONS = {"27k": "laser_27k", "203k": "laser_203k"}

FIELDS = ["resolution", "kernel", "scheme", "h_over_dx", "particles", "ranks", "chi",
          "chi_stable", "steps", "removed_volume_pct", "full_penetration", "penetration_time",
          "penetration_depth", "max_temperature", "min_temperature", "max_step_rise",
          "max_temperature_before_removal", "min_temperature_before_removal",
          "max_source_rise", "valid", "relative_residual", "fallback_rows", "pse_blend", "time_setup",
          "time_loop", "time_total", "seed_removed_volume_pct", "seed_full_penetration",
          "seed_runtime"]


def run_one(comm, resolution, kernel, scheme, h):
    scene = psph.load(RESOLUTIONS[resolution], [
        'output.dir=""', f"numerics.scheme={scheme}", f"numerics.kernel={kernel}",
        f"numerics.h_over_dx={h}", "numerics.auto_chi=true"])
    comm.barrier()
    start = time.perf_counter()
    result = psph.run(scene, comm)
    total = time.perf_counter() - start
    s = result["summary"]
    seed = SEED[(resolution, kernel)][scheme]
    k = H_OVER_DX.index(h)
    row = {
        "resolution": resolution, "kernel": kernel, "scheme": scheme, "h_over_dx": h,
        "particles": s["particles"], "ranks": s["ranks"], "chi": s["stability"]["chi"],
        "chi_stable": s["stability"]["chi_stable"], "steps": s["steps"],
        "removed_volume_pct": s["removed_volume_pct"],
        "full_penetration": int(s["full_penetration"]),
        "penetration_time": s["penetration_time"], "penetration_depth": s["penetration_depth"],
        "max_temperature": s["extremes"]["max_temperature"],
        "min_temperature": s["extremes"]["min_temperature"],
        "max_step_rise": s["extremes"]["max_step_rise"],
        **{k: s["extremes"][k] for k in ("max_temperature_before_removal",
                                         "min_temperature_before_removal", "max_source_rise")},
        "valid": int(validity(s, scene.config)),
        "relative_residual": s["energy"]["relative_residual"],
        "fallback_rows": s["fallback_rows"], "pse_blend": s["pse_blend"],
        "time_setup": s["time"]["setup"], "time_loop": s["time"]["loop"], "time_total": total,
        "seed_removed_volume_pct": seed[0][k], "seed_full_penetration": seed[1][k],
        "seed_runtime": seed[2][k],
    }
    depth = [(r["time"], r["penetration_depth"]) for r in result["series"]]
    return row, depth


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--only", choices=tuple(RESOLUTIONS), help="run one resolution")
    p.add_argument("--schemes", nargs="+", default=list(SCHEMES))
    args = p.parse_args()
    comm = world()
    resolutions = [args.only] if args.only else list(RESOLUTIONS)
    configs = [(r, k, s, h) for r in resolutions for k in KERNELS for s in args.schemes
               for h in H_OVER_DX]
    rows, depths = [], {}
    start = time.perf_counter()
    for n, config in enumerate(configs, 1):
        row, depth = run_one(comm, *config)
        rows.append(row)
        depths[config] = depth
        if comm.is_root:
            eta = (time.perf_counter() - start) / n * (len(configs) - n)
            print(f"[{n:2d}/{len(configs)}] {config[0]:4s} {config[1]:16s} {config[2]:5s} "
                  f"h={config[3]:<4}: removed {row['removed_volume_pct']:6.2f} %, full pen. "
                  f"{'yes' if row['full_penetration'] else 'no '}, valid {row['valid']}, "
                  f"{row['time_total']:5.1f} s; ETA {eta:4.0f} s", file=sys.stderr, flush=True)
    elapsed = time.perf_counter() - start
    if comm.is_root:
        write_outputs(rows, depths, elapsed, comm.size)


def write_outputs(rows, depths, elapsed, ranks):
    results = ROOT / "docs" / "results"
    figures = ROOT / "docs" / "figures"
    results.mkdir(parents=True, exist_ok=True)
    figures.mkdir(parents=True, exist_ok=True)
    with open(results / "laser_study.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        w.writerows(rows)
    with open(results / "laser_penetration.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["resolution", "kernel", "scheme", "h_over_dx", "time", "penetration_depth"])
        for (r, k, s, h), series in depths.items():
            for t, d in series:
                w.writerow([r, k, s, h, t, d])
    plot_penetration(depths, figures / "laser_penetration.png")
    plot_removed_volume(rows, figures / "laser_removed_volume.png")
    (ROOT / "docs" / "laser-study.md").write_text(markdown(rows, elapsed, ranks))


def plot_penetration(depths, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    resolutions = sorted({c[0] for c in depths}, key=list(RESOLUTIONS).index)
    fig, axes = plt.subplots(1, len(resolutions), figsize=(5.5 * len(resolutions), 4.2),
                             squeeze=False, sharey=True)
    for ax, res in zip(axes[0], resolutions):
        for scheme in SCHEMES:
            series = depths.get((res, "wendland_quintic", scheme, 1.5))
            if series:
                t, d = zip(*series)
                ax.plot([x * 1e6 for x in t], [y * 1e6 for y in d], label=scheme)
        ax.axhline(150.0, color="grey", lw=0.8, ls=":")
        ax.set_title(f"{res} particles, Wendland, h = 1.5 dx")
        ax.set_xlabel("time (us)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("penetration depth (um)")
    axes[0][0].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_removed_volume(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(figsize=(8, 4.2))
    x = np.arange(len(SCHEMES))
    series = [(res, src) for res in RESOLUTIONS for src in ("psph", "seed")]
    width = 0.8 / len(series)
    for n, (res, src) in enumerate(series):
        values = []
        for scheme in SCHEMES:
            match = [r for r in rows if r["resolution"] == res and r["scheme"] == scheme
                     and r["kernel"] == "wendland_quintic" and r["h_over_dx"] == 1.5]
            key = "removed_volume_pct" if src == "psph" else "seed_removed_volume_pct"
            v = match[0][key] if match else None
            values.append(np.nan if v is None else v)
        ax.bar(x + (n - (len(series) - 1) / 2) * width, values, width,
               label=f"{src} {res}", hatch="//" if src == "seed" else None, alpha=0.85)
    ax.set_xticks(x, SCHEMES)
    ax.set_ylabel("removed volume (% of the beam cylinder)")
    ax.set_title("Removed volume after 150 us (Wendland, h = 1.5 dx)")
    ax.legend(ncol=2, fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _pen(v):
    return "-" if v is None or v == "" else ("yes" if int(v) else "no")


SEED_COUPLING = ROOT / "docs" / "results" / "laser_study_seed_coupling.csv"
"""The study as it ran before the energy-exact coupling (each row its own scheme's weights,
the code of the commit that added this file; ``numerics.coupling = "rows"`` reproduces
it)."""


def coupling_change(rows) -> list[str]:
    """How much the energy-exact coupling moved the removed volumes (issue 12)."""
    if not SEED_COUPLING.exists():
        return []
    from psph.studies.results import read_csv

    key = lambda r: (r["resolution"], r["kernel"], r["scheme"], float(r["h_over_dx"]))  # noqa: E731
    old = {key(r): r for r in read_csv(SEED_COUPLING)}
    changes = []
    for r in rows:
        o = old.get(key(r))
        if o is not None:
            changes.append((r["removed_volume_pct"] - o["removed_volume_pct"], r, o))
    if not changes:
        return []
    moved = [c for c in changes if c[0] != 0.0]
    worst = max(changes, key=lambda c: abs(c[0]))
    d = sorted(abs(c[0]) for c in changes)
    out = ["## What the energy-exact coupling changed", "",
           f"Against the study before it (`{SEED_COUPLING.relative_to(ROOT)}`, each row its own "
           f"scheme's weights): {len(moved)} of {len(changes)} removed volumes moved, by a "
           f"median of {d[len(d) // 2]:.2f} and at most {abs(worst[0]):.2f} points "
           f"({worst[1]['resolution']}, {worst[1]['kernel']}, {worst[1]['scheme']}, h = "
           f"{worst[1]['h_over_dx']} dx: {worst[2]['removed_volume_pct']:.2f} -> "
           f"{worst[1]['removed_volume_pct']:.2f} %). Of them, "
           f"{sum(1 for c in moved if c[1]['scheme'] in ('RKPM', 'CSPM', 'ICSPM'))} are RKPM, "
           f"CSPM and ICSPM runs, whose pairs now take the mean of their rows' conductances "
           f"(`\"average\"`).", "",
           "| resolution | kernel | scheme | h/dx | removed volume before (%) | now (%) | "
           "residual before | now |", "|---|---|---|---|---|---|---|---|"]
    for delta, r, o in changes:
        if delta != 0.0:
            out.append(f"| {r['resolution']} | {r['kernel']} | {r['scheme']} | "
                       f"{r['h_over_dx']} | {o['removed_volume_pct']:.2f} | "
                       f"{r['removed_volume_pct']:.2f} | {o['relative_residual']:.1e} | "
                       f"{r['relative_residual']:.1e} |")
    return out + [""]


def markdown(rows, elapsed, ranks) -> str:
    invalid = sum(1 for r in rows if not r["valid"])
    out = [
        "# The seed's 72-configuration laser study, rerun",
        "",
        "Generated by `mpirun -n 2 .venv/bin/python studies/laser_study.py` (do not edit by hand).",
        f"{len(rows)} configurations on {ranks} ranks; the whole study took "
        f"**{elapsed:.0f} s** ({elapsed / 60:.1f} min) of wall time on this 2-core machine. "
        f"The seed's tables add up to about 125,000 s on one core.",
        "",
        f"**Valid configurations: {len(rows) - invalid} of {len(rows)}** (the seed: 64 of 72). "
        "Valid means (`psph/studies/validity.py`): no NaN or Inf; no live particle below "
        "min(T_0, T_inf) - 1 K; and at the end of every step, before removal takes the molten "
        "particles, none above T_m plus the largest rise the sources alone give a particle in "
        "one step, the bound of a discrete maximum principle (every live particle is below "
        "T_m when a step starts). Measured every step.",
        "",
        "Each cell: **psph** / seed. Removed volume in % of the cylinder pi r_b^2 l_z; full "
        "penetration; runtime in s (psph: setup + time loop on 2 ranks; seed: one core of an "
        "i5-4690). chi is 0.25 unless the stability limit of the operator is lower; then the "
        "limit is used and shown. Set-up of the runs: `docs/laser-model.md`.",
        "",
    ]
    for (res, kernel) in SEED:
        block = [r for r in rows if r["resolution"] == res and r["kernel"] == kernel]
        if not block:
            continue
        out += [f"## {res} particles, {kernel.replace('_', ' ')}", "",
                "| method | quantity | h = dx | h = 1.25 dx | h = 1.5 dx |",
                "|---|---|---|---|---|"]
        for scheme in SCHEMES:
            cells = {r["h_over_dx"]: r for r in block if r["scheme"] == scheme}
            if not cells:
                continue
            vol, pen, rt, chi = [], [], [], []
            for h in H_OVER_DX:
                r = cells[h]
                seed_vol = r["seed_removed_volume_pct"]
                mark = "" if r["valid"] else " (invalid)"
                vol.append(f"**{r['removed_volume_pct']:.2f}**{mark} / "
                           f"{'-' if seed_vol is None else f'{seed_vol:.2f}'}")
                pt = r["penetration_time"]
                when = f" at {pt * 1e6:.0f} us" if r["full_penetration"] else ""
                pen.append(f"**{_pen(r['full_penetration'])}**{when} / "
                           f"{_pen(r['seed_full_penetration'])}")
                rt.append(f"**{r['time_total']:.1f}** / {r['seed_runtime']}")
                chi.append(f"{r['chi']:.3g}" + ("" if r["chi"] == 0.25 else " (limit)"))
            out += [f"| {scheme} | rem. vol. (%) | " + " | ".join(vol) + " |",
                    "|  | full pen. | " + " | ".join(pen) + " |",
                    "|  | runtime (s) | " + " | ".join(rt) + " |",
                    "|  | chi | " + " | ".join(chi) + " |"]
        out.append("")
    out += coupling_change(rows)
    out += ["## Energy residual and conditioning", "",
            "The relative energy residual |absorbed - stored - lost - removed| / absorbed of "
            "each run: round-off where the pair coupling joins the rows (BSH, PSE and FMFS "
            "inside, `numerics.coupling = \"auto\"`) and where the averaged conductances do "
            "(RKPM, CSPM and ICSPM); the one configuration that keeps each row's own weights "
            "(RKPM, cubic spline, h = 1.25 dx, only with one-sided walls) does not run here.",
            "",
            "| resolution | kernel | scheme | h = dx | h = 1.25 dx | h = 1.5 dx |", "|---|---|---|---|---|---|"]
    for (res, kernel) in SEED:
        for scheme in SCHEMES:
            cells = {r["h_over_dx"]: r for r in rows if r["resolution"] == res
                     and r["kernel"] == kernel and r["scheme"] == scheme}
            if len(cells) == 3:
                out.append(f"| {res} | {kernel} | {scheme} | " + " | ".join(
                    f"{cells[h]['relative_residual']:.2e}" for h in H_OVER_DX) + " |")
    out += ["", "![penetration depth against time](figures/laser_penetration.png)", "",
            "![removed volume per scheme](figures/laser_removed_volume.png)", ""]
    return "\n".join(out)


if __name__ == "__main__":
    main()

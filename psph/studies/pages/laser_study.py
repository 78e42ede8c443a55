"""``docs/laser-study.md`` and its two figures from ``docs/results/laser_study.csv``,
``laser_penetration.csv``, ``laser_study_elapsed.json`` and
``laser_study_seed_coupling.csv`` (``studies/laser_study.py`` writes the first three)."""

from __future__ import annotations

import json

from psph.numerics.schemes import SCHEMES
from psph.studies.results import FIGURES, RESULTS, read_csv
from psph.studies.seed import SEED

PAGE = "docs/laser-study.md"
H_OVER_DX = (1.0, 1.25, 1.5)
RESOLUTIONS = ("27k", "203k")


def load(results=RESULTS):
    """``(rows, depths, elapsed, ranks)``: the study's rows, the depth against time of
    every run by ``(resolution, kernel, scheme, h/dx)``, its wall time and rank count."""
    rows = read_csv(results / "laser_study.csv")
    depths = {}
    for r in read_csv(results / "laser_penetration.csv"):
        key = (r["resolution"], r["kernel"], r["scheme"], r["h_over_dx"])
        depths.setdefault(key, []).append((r["time"], r["penetration_depth"]))
    timing = json.loads((results / "laser_study_elapsed.json").read_text())
    return rows, depths, timing["elapsed_s"], timing["ranks"]


def page(results=RESULTS) -> str:
    rows, _, elapsed, ranks = load(results)
    return markdown(rows, elapsed, ranks, results)


def figures(figures_dir=FIGURES, results=RESULTS) -> None:
    rows, depths, _, _ = load(results)
    figures_dir.mkdir(parents=True, exist_ok=True)
    plot_penetration(depths, figures_dir / "laser_penetration.png")
    plot_removed_volume(rows, figures_dir / "laser_removed_volume.png")


def plot_penetration(depths, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    resolutions = sorted({c[0] for c in depths}, key=RESOLUTIONS.index)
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


SEED_COUPLING = "laser_study_seed_coupling.csv"
"""The study as it ran before the energy-exact coupling (each row its own scheme's weights,
the code of the commit that added this file; ``numerics.coupling = "rows"`` reproduces
it)."""


def coupling_change(rows, results=RESULTS) -> list[str]:
    """How much the energy-exact coupling moved the removed volumes (issue 12)."""
    if not (results / SEED_COUPLING).exists():
        return []
    key = lambda r: (r["resolution"], r["kernel"], r["scheme"], float(r["h_over_dx"]))  # noqa: E731
    old = {key(r): r for r in read_csv(results / SEED_COUPLING)}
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
           f"Against the study before it (`docs/results/{SEED_COUPLING}`, each row its own "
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


def markdown(rows, elapsed, ranks, results=RESULTS) -> str:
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
    out += coupling_change(rows, results)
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

"""The accuracy-vs-cost page, its tables and Pareto plots, from the CSVs that
``run/accuracy_cost.py`` writes (psph's constants only: no MPI)."""

from __future__ import annotations

import json
import math
import statistics
from collections import defaultdict

from results_io import read_csv as _read  # run/, this module's own folder

from psph.numerics.integrate import FIXED_STAGES
from psph.numerics.schemes import SCHEMES

COLOURS = dict(zip(SCHEMES, ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple",
                             "tab:brown")))
MARKERS = {"euler": "o", "rk4": "s", "rkc": "^"}
RESOLUTION_MARKERS = {"27k": "o", "203k": "s", "672k": "D"}
INTEGRATOR_COLOURS = {"euler": "tab:blue", "rk4": "tab:green", "rkc": "tab:red"}
SHORT = {"cubic_spline": "cubic", "wendland_quintic": "Wendland"}
PULSE_TARGETS = (3e-3, 1e-3, 5e-4, 3e-4, 2e-4, 1e-4)
LASER_TARGETS = (5.0, 2.0, 1.0, 0.5)
LASER_DX_UM = {"27k": 5.0, "203k": 2.5, "672k": 5.0 / 3.0}
FRONT_REMOVED = 0.5  # percentage points: the removal front's tolerance in the summary
STAGES = FIXED_STAGES


def pareto(points, x, y):
    """The rows of ``points`` not beaten in both ``x`` and ``y`` (smaller is better),
    ordered by ``x``."""
    front, best = [], math.inf
    for p in sorted(points, key=lambda p: (p[x], p[y])):
        if p[y] < best:
            front.append(p)
            best = p[y]
    return front


def _label(r):
    return (f"{r['scheme']}/{SHORT[r['kernel']]}/h={r['h_over_dx']:g}/dx={r['dx']:g}/"
            f"{r['integrator']}")


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_pulse(rows, path, time_key, title):
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(13, 5), sharey=True)
    for ax, arrangement in zip(axes, ("regular", "jittered")):
        pts = [r for r in rows if r["arrangement"] == arrangement]
        for r in pts:
            ax.scatter(r[time_key], r["L2"], s=14, alpha=0.55, color=COLOURS[r["scheme"]],
                       marker=MARKERS[r["integrator"]], linewidths=0)
        front = pareto(pts, time_key, "L2")
        ax.step([p[time_key] for p in front], [p["L2"] for p in front], where="post",
                color="black", lw=1.2, label="Pareto front")
        for p in front:
            ax.annotate(f"{p['scheme']} {SHORT[p['kernel']]} {p['h_over_dx']:g} "
                        f"{p['integrator']}", (p[time_key], p["L2"]), fontsize=6,
                        xytext=(3, 3), textcoords="offset points")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(f"{arrangement} particles")
        ax.set_xlabel(f"{title} (s, 2 ranks)")
        ax.grid(alpha=0.3, which="both")
    axes[0].set_ylabel("L2 error against the exact pulse")
    _finish(plt, fig, axes[0], MARKERS, path,
            "Gaussian pulse: error against cost (dx = 1, 0.5, 0.25)")


def _finish(plt, fig, ax, markers, path, title):
    """A legend of the scheme colours and the ``markers`` (name -> marker) on ``ax``;
    the title; save and close."""
    for s in SCHEMES:
        ax.scatter([], [], color=COLOURS[s], label=s, s=14)
    for name, m in markers.items():
        ax.scatter([], [], color="grey", marker=m, label=name, s=14)
    ax.legend(fontsize=7, ncol=2)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_integrators(sweep, laser, path):
    plt = _plt()
    cases = sorted({(r["scheme"], r["kernel"], r["h_over_dx"], r["arrangement"]) for r in sweep})
    resolutions = [res for res in ("27k", "203k")
                   if any(r["sweep"] and r["resolution"] == res for r in laser)]
    panels = len(cases) + len(resolutions)
    fig, axes = plt.subplots(1, panels, figsize=(5 * panels, 4.3), squeeze=False)
    axes = axes[0]
    for ax, case in zip(axes, cases):
        for integrator, m in MARKERS.items():
            pts = sorted((r for r in sweep if (r["scheme"], r["kernel"], r["h_over_dx"],
                                               r["arrangement"]) == case
                          and r["integrator"] == integrator), key=lambda r: r["evaluations"])
            c = INTEGRATOR_COLOURS[integrator]
            ax.plot([r["evaluations"] for r in pts], [r["time_error"] for r in pts],
                    marker=m, color=c, label=f"{integrator}: time error")
            ax.plot([r["evaluations"] for r in pts], [r["L2"] for r in pts], marker=m,
                    color=c, ls=":", alpha=0.6, label=f"{integrator}: total error")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("rate evaluations (sparse products)")
        ax.set_title(f"pulse {case[0]} {SHORT[case[1]]} h={case[2]:g} {case[3]}")
        ax.grid(alpha=0.3, which="both")
    axes[0].set_ylabel("L2 error")
    axes[0].legend(fontsize=7)
    for ax, res in zip(axes[len(cases):], resolutions):
        for integrator, m in MARKERS.items():
            pts = sorted((r for r in laser if r["sweep"] and r["resolution"] == res
                          and r["integrator"] == integrator), key=lambda r: r["time_loop"])
            c = INTEGRATOR_COLOURS[integrator]
            ax.plot([r["time_loop"] for r in pts],
                    [max(r["removed_error_time"], 1e-3) for r in pts], marker=m, color=c,
                    label=f"{integrator}: removed volume")
            ax.plot([r["time_loop"] for r in pts],
                    [max(r["depth_error_time"], 1e-3) for r in pts], marker=m, ls=":",
                    color=c, alpha=0.6, label=f"{integrator}: depth (um)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("time loop (s, 2 ranks)")
        ax.set_title(f"laser {res}: error against Euler at chi = 1/16 (0 drawn at 1e-3)")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    if resolutions:
        axes[len(cases)].set_ylabel("removed volume (pct. points) / depth (um)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_laser(rows, path):
    plt = _plt()
    grid = [r for r in rows if not r["sweep"] and r["resolution"] != "reference"]
    fig, axes = plt.subplots(1, 2, figsize=(13, 5))
    for ax, key, what in ((axes[0], "removed_error", "removed volume (percentage points)"),
                          (axes[1], "depth_error", "penetration depth (um)")):
        for r in grid:
            ax.scatter(r["time_total"], max(r[key], 1e-2), color=COLOURS[r["scheme"]], s=16,
                       alpha=0.7, marker=RESOLUTION_MARKERS[r["resolution"]])
        front = pareto(grid, "time_total", key)
        ax.step([p["time_total"] for p in front], [max(p[key], 1e-2) for p in front],
                where="post", color="black", lw=1.2, label="Pareto front")
        for p in front:
            ax.annotate(f"{p['resolution']} {p['scheme']} {SHORT[p['kernel']]} "
                        f"{p['h_over_dx']:g}", (p["time_total"], max(p[key], 1e-2)),
                        fontsize=6, xytext=(3, 3), textcoords="offset points")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("setup + time loop (s, 2 ranks)")
        ax.set_ylabel(f"error of the {what} against the finest run")
        ax.grid(alpha=0.3, which="both")
    _finish(plt, fig, axes[0], RESOLUTION_MARKERS, path,
            "Laser drilling: error against the finest run, and cost")


def _median_ratio(rows, key, num, den, by):
    """Median over matching configurations of ``row(num)[key] / row(den)[key]``, where
    ``num``/``den`` are dicts of the fields that differ and ``by`` the fields that match."""
    index = defaultdict(dict)
    for r in rows:
        index[tuple(r[b] for b in by)][tuple(sorted((k, r[k]) for k in num))] = r
    ratios = []
    for group in index.values():
        a = group.get(tuple(sorted(num.items())))
        b = group.get(tuple(sorted(den.items())))
        if a and b and b[key] and a[key]:
            ratios.append(a[key] / b[key])
    return statistics.median(ratios) if ratios else math.nan


def markdown(pulse, sweep, laser, jit, elapsed) -> str:
    out = ["# What accuracy costs in time",
           "",
           "Generated by `run/accuracy_cost.py` from its CSVs in `docs/results/` "
           "(`accuracy_cost_*.csv`); regenerate everything with",
           "`source run/env.sh; .venv/bin/python run/accuracy_cost.py`"
           + (f" ({sum(elapsed.values()) / 60:.0f} minutes: "
              + ", ".join(f"{k} {v:.0f} s" for k, v in elapsed.items()) + ")" if elapsed else "")
           + ", or redraw this page with `--parts report`. Times are wall seconds on "
           "this 2-core machine, 2 ranks with one Numba thread each, warm JIT cache; "
           "errors are RMS (`L2`) over the updated particles against the exact solution "
           "(`psph/cases/gaussian_pulse.py`).",
           ""]
    out += in_short(pulse, sweep, laser)
    # --- recommendations ------------------------------------------------------------
    out += ["## For a target error, the cheapest configuration (Gaussian pulse)", "",
            "Cheapest by setup + time loop, over every scheme, kernel, h/dx, dx and "
            "integrator that reaches the target on that arrangement. A run counts as "
            "reaching it only if the same operator stepped by RK4 does too (its error is "
            "then the spatial error alone): at these steps Euler's time error cancels part "
            "of the spatial error, a coincidence of the step size, not accuracy (see the "
            "caveat above). The L2 shown is the larger of the two. The pulse's loop is "
            "short (0.2 time units), so setup dominates; the right half ranks by the loop "
            "alone, which is what matters for long runs.", "",
            "| target L2 | arrangement | cheapest (setup + loop) | L2 | time (s) | "
            "cheapest (loop only) | L2 | loop (s) |",
            "|---|---|---|---|---|---|---|---|"]
    for target in PULSE_TARGETS:
        for arrangement in ("regular", "jittered"):
            ok = [r for r in pulse if r["arrangement"] == arrangement
                  and r["L2_reliable"] <= target]
            if not ok:
                out.append(f"| {target:g} | {arrangement} | none reaches it | | | | | |")
                continue
            a = min(ok, key=lambda r: r["time_total"])
            b = min(ok, key=lambda r: r["time_loop"])
            out.append(f"| {target:g} | {arrangement} | {_label(a)} | "
                       f"{a['L2_reliable']:.2e} | {a['time_total']:.3f} | {_label(b)} | "
                       f"{b['L2_reliable']:.2e} | {b['time_loop']:.3f} |")
    out += ["", "![pulse, setup + loop](figures/accuracy_cost_pulse.png)", "",
            "![pulse, loop only](figures/accuracy_cost_pulse_loop.png)", ""]
    # --- what each step up costs ------------------------------------------------------
    out += ["## What each step up in accuracy costs", "",
            "Medians over the matching configurations at dx = 0.25 with RK4 (kernels and "
            "h/dx matched pairwise): time ratios against BSH, and how many times lower "
            "the error is (above 1: more accurate than BSH).", "",
            "| scheme | arrangement | setup vs BSH | loop vs BSH | memory vs BSH | "
            "error: BSH / scheme |", "|---|---|---|---|---|---|"]
    fine = [r for r in pulse if r["dx"] == 0.25 and r["integrator"] == "rk4"]
    by = ("kernel", "h_over_dx", "arrangement")
    for arrangement in ("regular", "jittered"):
        sub = [r for r in fine if r["arrangement"] == arrangement]
        for s in SCHEMES[1:]:
            setup = _median_ratio(sub, "time_setup", {"scheme": s}, {"scheme": "BSH"}, by)
            loop = _median_ratio(sub, "time_loop", {"scheme": s}, {"scheme": "BSH"}, by)
            mem = _median_ratio(sub, "memory_operator_mb", {"scheme": s}, {"scheme": "BSH"}, by)
            err = _median_ratio(sub, "L2", {"scheme": "BSH"}, {"scheme": s}, by)
            out.append(f"| {s} | {arrangement} | {setup:.2f}x | {loop:.2f}x | {mem:.2f}x | "
                       f"{err:.2f}x |")
    out += ["", "Other steps, medians over every scheme and kernel (RK4):", "",
            "| step | arrangement | setup | loop | memory | error: before / after |",
            "|---|---|---|---|---|---|"]
    steps = [("h = 1.25 dx -> 1.5 dx (dx = 0.25)", "h_over_dx", 1.25, 1.5,
              ("scheme", "kernel", "arrangement", "dx")),
             ("h = 1.0 dx -> 1.25 dx (dx = 0.25)", "h_over_dx", 1.0, 1.25,
              ("scheme", "kernel", "arrangement", "dx")),
             (f"dx = 0.5 -> 0.25 ({_particles(pulse, 0.25) / max(_particles(pulse, 0.5), 1):.2f}x "
              "particles)", "dx", 0.5, 0.25,
              ("scheme", "kernel", "arrangement", "h_over_dx")),
             ("cubic spline -> Wendland (dx = 0.25)", "kernel", "cubic_spline",
              "wendland_quintic", ("scheme", "h_over_dx", "arrangement", "dx"))]
    rk4 = [r for r in pulse if r["integrator"] == "rk4"]
    for name, key, before, after, match in steps:
        for arrangement in ("regular", "jittered"):
            sub = [r for r in rk4 if r["arrangement"] == arrangement
                   and (key == "dx" or r["dx"] == 0.25)]
            ratio = [_median_ratio(sub, q, {key: after}, {key: before}, match)
                     for q in ("time_setup", "time_loop", "memory_operator_mb")]
            err = _median_ratio(sub, "L2", {key: before}, {key: after}, match)
            out.append(f"| {name} | {arrangement} | {ratio[0]:.2f}x | {ratio[1]:.2f}x | "
                       f"{ratio[2]:.2f}x | {err:.2f}x |")
    # --- time split and memory --------------------------------------------------------
    out += ["", f"## Where the time goes, and memory (dx = 0.25, "
            f"{_particles(pulse, 0.25):,} particles, RK4, jittered, Wendland, h = 1.5 dx)", "",
            "| scheme | neighbours (s) | weights (s) | stable step (s) | loop (s) | "
            "operator (MB) | neighbour list (MB) | nnz | L2 |",
            "|---|---|---|---|---|---|---|---|---|"]
    for s in SCHEMES:
        m = [r for r in pulse if r["scheme"] == s and r["dx"] == 0.25 and r["h_over_dx"] == 1.5
             and r["kernel"] == "wendland_quintic" and r["arrangement"] == "jittered"
             and r["integrator"] == "rk4"]
        if m:
            r = m[0]
            out.append(f"| {s} | {r['time_neighbors']:.3f} | {r['time_weights']:.3f} | "
                       f"{r['time_stability']:.3f} | {r['time_loop']:.3f} | "
                       f"{r['memory_operator_mb']:.1f} | {r['memory_neighbors_mb']:.1f} | "
                       f"{r['nnz']:.0f} | {r['L2']:.2e} |")
    if jit:
        out += ["", "**JIT compilation** a process pays once for a scheme (the first "
                "Gaussian-pulse run at dx = 1 minus the second, in a fresh serial process; "
                "cold: empty Numba cache, warm: the cache the cold run filled; "
                "`import psph` measured apart):", "",
                "| scheme | cold JIT (s) | warm-cache load (s) | import psph (s) |",
                "|---|---|---|---|"]
        for s in SCHEMES:
            cold = [r for r in jit if r["scheme"] == s and r["cache"] == "cold"]
            warm = [r for r in jit if r["scheme"] == s and r["cache"] == "warm"]
            if cold and warm:
                out.append(f"| {s} | {cold[0]['jit_s']:.1f} | {warm[0]['jit_s']:.2f} | "
                           f"{warm[0]['import_s']:.2f} |")
    # --- integrators ------------------------------------------------------------------
    out += ["", "## Integrators: does RKC beat Euler and RK4 at equal error?", "",
            "Step-size sweeps at dx = 0.25. *Time error* is the RMS difference from the same "
            "operator stepped by RK4 at chi = 0.01 (the error the step adds); *total* is "
            "against the exact pulse. Cost is in rate evaluations (one sparse product "
            "each; the loop time is proportional). For each target time error, the fewest "
            "evaluations each integrator needs (interpolated on its sweep: log-log "
            "between neighbouring step sizes; `<= n`: already met at its largest step), "
            "and the total error of the cheapest integrator's first sweep point that "
            "meets the target:", "",
            "| case | target time error | Euler | RK4 | RKC | cheapest | "
            "its total error |", "|---|---|---|---|---|---|---|"]
    cases = sorted({(r["scheme"], r["kernel"], r["h_over_dx"], r["arrangement"]) for r in sweep})
    for case in cases:
        sub = [r for r in sweep
               if (r["scheme"], r["kernel"], r["h_over_dx"], r["arrangement"]) == case]
        for target in (1e-3, 3e-4, 1e-4, 1e-5):
            need = {}
            for integrator in MARKERS:
                need[integrator] = _evaluations_for(
                    [r for r in sub if r["integrator"] == integrator], target)
            best = min(need, key=lambda k: need[k][0] if need[k] else math.inf)
            there = min((r for r in sub if r["integrator"] == best
                         and r["time_error"] <= target), key=lambda r: r["evaluations"],
                        default=None)
            total = f"{there['L2']:.2e} (chi = {there['chi']:g})" if there else "-"
            out.append(f"| {case[0]} {SHORT[case[1]]} h={case[2]:g} {case[3]} | {target:g} | "
                       + " | ".join(_cell(need[i]) for i in MARKERS)
                       + f" | {best if need[best] else '-'} | {total} |")
    out += ["", "Every point of the sweeps:", "",
            "| case | integrator | chi | stages | steps | evaluations | time error | total "
            "L2 | loop (s) |", "|---|---|---|---|---|---|---|---|---|"]
    for r in sweep:
        out.append(f"| {r['scheme']} {SHORT[r['kernel']]} h={r['h_over_dx']:g} "
                   f"{r['arrangement']} | {r['integrator']} | {r['chi']:g} | "
                   f"{r['stages']:.0f} | {r['steps']:.0f} | {r['evaluations']:.0f} | "
                   f"{r['time_error']:.2e} | {r['L2']:.2e} | {r['time_loop']:.3f} |")
    out += ["", "![integrators](figures/accuracy_cost_integrators.png)", ""]
    # --- laser ------------------------------------------------------------------------
    ref = [r for r in laser if r["resolution"] == "reference"]
    if ref:
        ref = ref[0]
        out += ["## The laser case: error against the finest run", "",
                f"Reference: {ref['particles']:.0f} particles, {ref['scheme']}, "
                f"{SHORT[ref['kernel']]}, h = {ref['h_over_dx']:g} dx: removed volume "
                f"{ref['removed_volume_pct']:.2f} %, penetration depth "
                f"{ref['penetration_depth_um']:.2f} um, {ref['time_total']:.0f} s. Errors "
                "are absolute: percentage points of the beam cylinder, and um.", "",
                "| target removed-volume error | cheapest | removed (%) | error | depth "
                "error (um) | time (s) |", "|---|---|---|---|---|---|"]
        grid = [r for r in laser if not r["sweep"] and r["resolution"] != "reference"]
        for target in LASER_TARGETS:
            ok = [r for r in grid if r["removed_error"] <= target]
            if not ok:
                out.append(f"| {target:g} | none reaches it | | | | |")
                continue
            a = min(ok, key=lambda r: r["time_total"])
            out.append(f"| {target:g} | {a['resolution']} {a['scheme']} "
                       f"{SHORT[a['kernel']]} h={a['h_over_dx']:g} | "
                       f"{a['removed_volume_pct']:.2f} | {a['removed_error']:.2f} | "
                       f"{a['depth_error']:.2f} | {a['time_total']:.1f} |")
        out += ["", "By resolution (median over its runs; min - max):", "",
                "| particles | removed-volume error | depth error (um) | setup (s) | loop (s) |",
                "|---|---|---|---|---|"]
        for res in ("27k", "203k", "672k"):
            sub = [r for r in grid if r["resolution"] == res]
            if sub:
                def span(k):
                    v = [r[k] for r in sub]
                    return f"{statistics.median(v):.2f} ({min(v):.2f} - {max(v):.2f})"
                runs = (f"{len(sub)} runs: " + "/".join(sorted({r["scheme"] for r in sub},
                                                               key=SCHEMES.index))
                        + ", " + "/".join(sorted({SHORT[r["kernel"]] for r in sub}))
                        + ", h = " + "/".join(f"{h:g}" for h in sorted({r["h_over_dx"]
                                                                        for r in sub})))
                out.append(f"| {res} ({runs}) | {span('removed_error')} | "
                           f"{span('depth_error')} | {span('time_setup')} | "
                           f"{span('time_loop')} |")
        out += ["", "![laser](figures/accuracy_cost_laser.png)", "",
                "### Integrators and the removal front", "",
                f"Each integrator at growing steps ({_laser_case(laser)}); "
                "the *time error* is against Euler at chi = 1/16 at the same resolution, so "
                "it is the error the step size alone adds to the removed volume and depth.", "",
                "| particles | integrator | chi | stages | steps | removed (%) | time error "
                "(pct. points) | depth time error (um) | error vs the finest | loop (s) |",
                "|---|---|---|---|---|---|---|---|---|---|"]
        for r in (r for r in laser if r["sweep"]):
            out.append(f"| {r['resolution']} | {r['integrator']} | {r['chi']:g} | "
                       f"{r['stages'] or STAGES[r['integrator']]:.0f} | {r['steps']:.0f} | "
                       f"{r['removed_volume_pct']:.2f} | {r['removed_error_time']:.2f} | "
                       f"{r['depth_error_time']:.2f} | {r['removed_error']:.2f} | "
                       f"{r['time_loop']:.2f} |")
    out.append("")
    return "\n".join(out)


def in_short(pulse, sweep, laser) -> list[str]:
    """The page's summary: a few sentences whose every figure comes from the CSVs."""
    out = ["## In short", ""]
    fine = [r for r in pulse if r["dx"] == 0.25 and r["integrator"] == "rk4"]
    by = ("kernel", "h_over_dx", "arrangement")
    for arrangement in ("jittered", "regular"):
        sub = [r for r in fine if r["arrangement"] == arrangement]
        ratio = {k: _median_ratio(sub, k, {"scheme": "FMFS"}, {"scheme": "BSH"}, by)
                 for k in ("time_setup", "time_loop")}
        err = _median_ratio(sub, "L2", {"scheme": "BSH"}, {"scheme": "FMFS"}, by)
        out.append(f"- On {arrangement} particles (dx = 0.25, RK4, medians over kernels and "
                   f"h), FMFS costs {ratio['time_setup']:.2f}x BSH in setup and "
                   f"{ratio['time_loop']:.2f}x in the loop, and its error is {err:.2f}x "
                   f"{'lower' if err >= 1 else 'higher'}.")
    for arrangement in ("jittered", "regular"):
        pts = [r for r in pulse if r["arrangement"] == arrangement]
        best = min(pts, key=lambda r: r["L2_reliable"])
        cheap = min((r for r in pts if r["L2_reliable"] <= 2 * best["L2_reliable"]),
                    key=lambda r: r["time_total"])
        out.append(f"- The lowest (spatial) error on {arrangement} particles is "
                   f"{best['L2_reliable']:.2e} ({_label(best)}, {best['time_total']:.2f} s); "
                   f"within 2x of it, the cheapest is {_label(cheap)}: "
                   f"{cheap['L2_reliable']:.2e} in {cheap['time_total']:.2f} s.")
    cases = sorted({(r["scheme"], r["kernel"], r["h_over_dx"], r["arrangement"]) for r in sweep})
    for case in cases:
        sub = [r for r in sweep
               if (r["scheme"], r["kernel"], r["h_over_dx"], r["arrangement"]) == case]
        need = {i: _evaluations_for([r for r in sub if r["integrator"] == i], 1e-4)
                for i in MARKERS}
        text = ", ".join(f"{i} {_cell(need[i])}" for i in MARKERS)
        rk4 = [r for r in sub if r["integrator"] == "rk4"]
        spatial = f"; the spatial error there is {rk4[0]['L2']:.1e}" if rk4 else ""
        out.append(f"- Time integration ({case[0]}, {SHORT[case[1]]}, h = {case[2]:g} dx, "
                   f"{case[3]}): rate evaluations for a time error of 1e-4: {text}{spatial}.")
    grid = [r for r in laser if not r["sweep"] and r["resolution"] != "reference"]
    if grid:
        for target in (1.0, 2.0):
            ok = [r for r in grid if r["removed_error"] <= target]
            if ok:
                a = min(ok, key=lambda r: r["time_total"])
                out.append(f"- Laser: the cheapest run whose removed volume is within "
                           f"{target:g} percentage point(s) of the finest is {a['resolution']} "
                           f"{a['scheme']} {SHORT[a['kernel']]} h = {a['h_over_dx']:g} dx "
                           f"({a['time_total']:.1f} s).")
                break
        sweep_l = [r for r in laser if r["sweep"]]
        for res in ("27k", "203k"):
            sub = [r for r in sweep_l if r["resolution"] == res
                   and not (r["integrator"] == "euler" and r["chi"] == 0.0625)]  # the reference
            within = {}
            for depth_tol, how in ((0.0, "the same depth"),
                                   (LASER_DX_UM[res], f"the depth within one dx "
                                                      f"({LASER_DX_UM[res]:g} um)")):
                best = {}
                for integrator in MARKERS:
                    ok = [r for r in sub if r["integrator"] == integrator
                          and r["removed_error_time"] <= FRONT_REMOVED
                          and r["depth_error_time"] <= depth_tol + 1e-9]
                    if ok:
                        best[integrator] = min(ok, key=lambda r: r["time_loop"])
                text = ", ".join(f"{i} at chi = {r['chi']:g} ({r['time_loop']:.2f} s)"
                                 for i, r in best.items()) or "none but the reference"
                verdict = ""
                if {"euler", "rkc"} <= set(best):
                    e, c = best["euler"], best["rkc"]
                    verdict = (f" RKC {'beats' if c['time_loop'] < e['time_loop'] else 'does not beat'}"
                               f" Euler here ({c['time_loop'] / e['time_loop']:.2f}x its loop).")
                out.append(f"- The removal front at {res}, with the removed volume within "
                           f"{FRONT_REMOVED:g} points and {how} of Euler at chi = 1/16: the "
                           f"fastest step of each integrator is {text}.{verdict}")
                within = best
            if res == "27k":
                out.append("  At 27k the removed volume moves by several points between "
                           "neighbouring steps (whole particles leave at once): judge by 203k.")
            rkc = within.get("rkc")  # the fastest RKC step within the looser tolerance
            larger = sorted((r for r in sub if r["integrator"] == "rkc" and rkc is not None
                             and r["chi"] > rkc["chi"]), key=lambda r: r["chi"])
            if res == "203k" and larger:
                n = larger[0]
                euler_max = max((r["chi"] for r in sub if r["integrator"] == "euler"),
                                default=None)
                out.append(f"  The removal front, not stability, limits RKC: its next step, "
                           f"chi = {n['chi']:g}, is stable but puts the depth "
                           f"{n['depth_error_time']:.1f} um and the removed volume "
                           f"{n['removed_error_time']:.2f} points off."
                           + ("" if euler_max is None
                              else f" (Euler's sweep stops at chi = {euler_max:g}.)"))
        cancel = _euler_cancellation(pulse, sweep)
        if cancel:
            out.append(cancel)
    out.append("")
    return out


def _cell(need):
    """A table cell for :func:`_evaluations_for`'s answer."""
    if not need:
        return "not reached"
    value, bound = need
    return f"<= {value:.0f}" if bound else f"{value:.0f}"


def _particles(pulse, dx):
    """The particle count of the pulse runs at ``dx`` (0 if there are none)."""
    return int(max((r["particles"] for r in pulse if r["dx"] == dx), default=0))


def _laser_case(laser):
    r = next((r for r in laser if r["sweep"]), None)
    return "no sweep" if r is None else (
        f"{r['scheme']}, {SHORT[r['kernel']]}, h = {r['h_over_dx']:g} dx")


def _euler_cancellation(pulse, sweep):
    """A sentence on how often Euler's total error is below RK4's at the same setting."""
    pairs = defaultdict(dict)
    for r in pulse:
        if r["integrator"] in ("euler", "rk4") and r["dx"] == 0.25:
            key = (r["scheme"], r["kernel"], r["h_over_dx"], r["arrangement"])
            pairs[key][r["integrator"]] = r["L2"]
    both = [p for p in pairs.values() if len(p) == 2]
    if not both:
        return ""
    lower = sum(1 for p in both if p["euler"] < p["rk4"])
    fmfs = [r for r in sweep if r["scheme"] == "FMFS"]
    at = {(r["integrator"], r["chi"]): r for r in fmfs}
    e, k = at.get(("euler", 0.25)), at.get(("rk4", 0.25))
    detail = ""
    if e and k:
        euler = sorted((r for r in fmfs if r["integrator"] == "euler"), key=lambda r: r["chi"])
        detail = (f" ({e['scheme']}, {SHORT[e['kernel']]}, h = {e['h_over_dx']:g} dx, "
                  f"{e['arrangement']}: Euler's time error {e['time_error']:.1e} "
                  f"against RK4's {k['time_error']:.0e}, yet total errors "
                  + ", ".join(f"{r['L2']:.1e} at chi = {r['chi']:g}" for r in euler)
                  + f" against RK4's {k['L2']:.1e})")
    return (f"- Caveat: at dx = 0.25 and chi = 0.25 Euler's total error is below RK4's in "
            f"{lower} of {len(both)} configurations. That is not accuracy: Euler's "
            "first-order time error has the opposite sign of the spatial error and cancels "
            f"part of it, by an amount that depends on the step{detail}. RK4's total error "
            "is the spatial error alone, so the tables below count a run as reaching a "
            "target only if RK4 with the same operator does; the plots show the measured "
            "errors, cancellation included.")


def _evaluations_for(points, target):
    """``(evaluations, bound)`` at which ``time_error`` reaches ``target``: interpolated
    log-log between the sweep's neighbouring points, or, when the cheapest point already
    meets it, that point's count as an upper bound (``bound`` True); None if no point
    reaches it."""
    pts = sorted(points, key=lambda r: r["evaluations"])
    if not pts:
        return None
    if pts[0]["time_error"] <= target:
        return pts[0]["evaluations"], True
    for a, b in zip(pts, pts[1:]):
        if b["time_error"] <= target < a["time_error"] and b["time_error"] > 0:
            f = math.log(target / a["time_error"]) / math.log(b["time_error"] / a["time_error"])
            return math.exp(math.log(a["evaluations"])
                            + f * math.log(b["evaluations"] / a["evaluations"])), False
    return None


def report(results, figures, page):
    figures.mkdir(parents=True, exist_ok=True)
    pulse = _read(results / "accuracy_cost_pulse.csv")
    spatial = {(r["scheme"], r["kernel"], r["h_over_dx"], r["dx"], r["arrangement"]): r["L2"]
               for r in pulse if r["integrator"] == "rk4"}
    for r in pulse:  # an error counts only as low as RK4's with the same operator
        key = (r["scheme"], r["kernel"], r["h_over_dx"], r["dx"], r["arrangement"])
        r["L2_reliable"] = max(r["L2"], spatial.get(key, r["L2"]))
    sweep = _read(results / "accuracy_cost_pulse_integrators.csv")
    laser = _read(results / "accuracy_cost_laser.csv")
    jit_path = results / "accuracy_cost_jit.csv"
    jit = _read(jit_path) if jit_path.exists() else []
    times = results / "accuracy_cost_elapsed.json"
    elapsed = json.loads(times.read_text()) if times.exists() else {}
    plot_pulse(pulse, figures / "accuracy_cost_pulse.png", "time_total", "setup + time loop")
    plot_pulse(pulse, figures / "accuracy_cost_pulse_loop.png", "time_loop", "time loop")
    plot_integrators(sweep, laser, figures / "accuracy_cost_integrators.png")
    plot_laser(laser, figures / "accuracy_cost_laser.png")
    page.write_text(markdown(pulse, sweep, laser, jit, elapsed))
    print(f"wrote {page} and docs/figures/accuracy_cost_*.png")

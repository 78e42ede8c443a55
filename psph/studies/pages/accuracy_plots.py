"""The Pareto plots of ``docs/accuracy-vs-cost.md`` (``docs/figures/accuracy_cost_*.png``),
from the same CSVs as :mod:`.accuracy`."""

from __future__ import annotations

from psph.numerics.schemes import SCHEMES
from psph.studies.convergence import pareto_front
from psph.studies.pages.accuracy import (COLOURS, INTEGRATOR_COLOURS, MARKERS,
                                         RESOLUTION_MARKERS, SHORT, load)
from psph.studies.results import FIGURES, RESULTS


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
        front = pareto_front(pts, time_key, "L2")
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
        front = pareto_front(grid, "time_total", key)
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


def figures(figures_dir=FIGURES, results=RESULTS) -> None:
    figures_dir.mkdir(parents=True, exist_ok=True)
    pulse, sweep, laser, _, _ = load(results)
    plot_pulse(pulse, figures_dir / "accuracy_cost_pulse.png", "time_total", "setup + time loop")
    plot_pulse(pulse, figures_dir / "accuracy_cost_pulse_loop.png", "time_loop", "time loop")
    plot_integrators(sweep, laser, figures_dir / "accuracy_cost_integrators.png")
    plot_laser(laser, figures_dir / "accuracy_cost_laser.png")

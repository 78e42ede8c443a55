"""What a sheet run reports: one diagnostics row a step, the extremes, the summary.

Every step reduces its figures over ranks in one collective (:meth:`SheetReport.diagnostics`):
removed volume, penetration, label counts, stored energy, the energy ledger, the
temperature range. The extremes of the run are kept in two places:

- ``max_temperature`` / ``min_temperature``: over the live particles *after* the step's
  removal (what remains);
- ``max_temperature_before_removal`` / ``min_temperature_before_removal``: over every
  live particle at the end of each step, *before* removal takes the molten ones, with
  ``max_source_rise``, the largest rise one step's sources alone can give a particle
  (``dt`` times the largest heating rate). A discrete maximum principle with sources
  bounds the first by ``T_m + max_source_rise`` (every live particle is below ``T_m``
  when a step starts; conduction with positive weights only averages); see
  :func:`psph.studies.validity.validity`.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numba import njit

from psph.geometry import labels
from psph.geometry.labels import REMOVED
from psph.log import logger
from psph.numerics.conditioning import conditioning


class SheetReport:
    """Diagnostics and summary of one sheet run (see the module docstring)."""

    def __init__(self, case, watchdog):
        self.case = case
        self.watchdog = watchdog  # its pass gives the range before removal
        self.penetration_time = math.nan
        self.extremes = {"min_temperature": math.inf, "max_temperature": -math.inf,
                         "max_step_rise": 0.0, "min_temperature_before_removal": math.inf,
                         "max_temperature_before_removal": -math.inf, "max_source_rise": 0.0}
        self._rebuilt_bound = 0.0
        self._before = (-math.inf, math.inf)
        self._source_rise = 0.0
        # the depth is measured from the workpiece's top on the beam axis, through it
        laser = case.config.effects.laser
        cx, cy = case.workpiece.centre_xy()
        self.axis = case.workpiece.axis_column(cx + (laser.offset_x if laser else 0.0),
                                               cy + (laser.offset_y if laser else 0.0))
        self.bottoms = case.workpiece.column_bottoms()
        self._never = np.zeros(0)  # no removal: no removal times

    # --- a check of the step: the temperatures before removal --------------------------
    def local_figures(self, sim) -> list:
        """After the integration, before the updates (removal): the live temperature range
        (the watchdog's, which runs first) and the step's largest rise from the sources
        (their lists are still this step's; the sum of each source's largest rate bounds
        any particle's sum of rates)."""
        self._before = self.watchdog.range
        start = sim.t_begin + (sim.step_index - 1) * sim.dt
        self._source_rise = sim.dt * sum(s.max_heating_rate(start) for s in sim.sources)
        return []

    def verdict(self, sim, totals) -> None:
        pass

    def rebuilt_rows_bound(self, local_bound):
        """Record the Gershgorin bound of rows just rebuilt on this rank (local).

        A rebuilt row can have a larger bound than any row at set-up (a corrected scheme
        on a support cut by the hole, ``numerics.truncated_rows = "scheme"``). The bound
        goes over ranks with the step's diagnostics; if the step is then no longer
        provably stable, the root rank warns once and the summary records it; the
        watchdog still stops a run that actually blows up.
        """
        self._rebuilt_bound = max(self._rebuilt_bound, float(local_bound))

    def _check_bound(self, sim, bound):
        """A rebuilt row whose Gershgorin disc is larger than every row's at set-up may
        carry eigenvalues beyond the set-up spectrum: scale the spectral bound by the
        ratio (a heuristic; the watchdog stops a run that actually blows up)."""
        st = sim.stability
        bound += st.get("source_shift", 0.0)  # the set-up's bound counts the sources too
        if bound <= st["gershgorin_bound"]:
            return
        st["spectral_bound"] *= bound / st["gershgorin_bound"]
        st["gershgorin_bound"] = bound
        st["chi_stable"] = st["stability_interval"] / (st["spectral_bound"]
                                                       * self.case.lattice.dx**2)
        if st["chi"] > st["chi_stable"] and "unstable_from_step" not in st:
            st["unstable_from_step"] = sim.step_index
            if sim.comm.is_root:  # the same on every rank: say it once
                logger(sim.comm).warning(
                    f"step {sim.step_index}: rows rebuilt after removal lower the stability "
                    f"limit to chi <= {st['chi_stable']:.4g}, below chi = {st['chi']}")

    # --- one row a step ----------------------------------------------------------------
    def diagnostics(self, sim, absorbed, lost) -> dict:
        """Reduce this step's figures over ranks (one sum and one max) into a row."""
        case = self.case
        n = sim.particles.n_owned
        lattice = case.lattice
        top, thickness = self.axis
        removal = sim.effect("removal")
        when = removal.removed_time if removal is not None else self._never
        local = _statistics(sim.field, sim.temperature(sim.field), sim.previous, case.label,
                            case.heat_capacity,
                            sim.particles.volume, sim.particles.positions, case.ijk, n,
                            case.config.material.initial_temperature, top, self.bottoms,
                            lattice.counts[0], when)
        (removed_volume, n0, n1, n2, n3, stored, full_pen, max_t, min_t, depth, rise,
         through) = local
        sums, maxs = sim.comm.sum_and_max(
            [removed_volume, n0, n1, n2, n3, stored, full_pen, absorbed, lost],
            [max_t, -min_t, depth, rise, self._rebuilt_bound, self._before[0],
             -self._before[1], self._source_rise, -through])
        self._rebuilt_bound = 0.0
        self._check_bound(sim, float(maxs[4]))
        ledger = sim.context.ledger
        ledger.absorbed += float(sums[7])
        ledger.lost += float(sums[8])
        cylinder = math.pi * beam_radius(case.config) ** 2 * thickness  # > 0 (axis_column)
        full = sums[6] > 0
        if full and math.isnan(self.penetration_time):
            # when the first bottom particle went (within the step, with the cascade)
            first = -float(maxs[8])
            self.penetration_time = first if math.isfinite(first) else sim.t
        ex = self.extremes
        ex["max_temperature"] = max(ex["max_temperature"], maxs[0])
        ex["min_temperature"] = min(ex["min_temperature"], -maxs[1])
        ex["max_step_rise"] = max(ex["max_step_rise"], maxs[3])
        ex["max_temperature_before_removal"] = max(ex["max_temperature_before_removal"],
                                                   float(maxs[5]))
        ex["min_temperature_before_removal"] = min(ex["min_temperature_before_removal"],
                                                   -float(maxs[6]))
        ex["max_source_rise"] = max(ex["max_source_rise"], float(maxs[7]))
        stored = float(sums[5])
        return {
            "step": sim.step_index,
            "time": sim.t,
            "removed_volume_pct": 100.0 * sums[0] / cylinder,
            "removed_volume": float(sums[0]),
            "penetration_depth": float(maxs[2]),
            "full_penetration": int(full),
            "max_temperature": float(maxs[0]),
            "min_temperature": float(-maxs[1]),
            "n_interior": int(sums[1]),
            "n_wall": int(sums[2]),
            "n_surface": int(sums[3]),
            "n_removed": int(sums[4]),
            "absorbed": ledger.absorbed,
            "lost": ledger.lost,
            "stored": stored,
            "removed_energy": ledger.removed,
            "residual": ledger.residual(stored),
            "relative_residual": ledger.relative_residual(stored),
            "absorbed_power": float(sums[7]) / sim.dt,
            "lost_power": float(sums[8]) / sim.dt,
            "wall_time": 0.0,
        }

    # --- the run's summary -------------------------------------------------------------
    def gather_fields(self, sim) -> dict | None:
        """The owned fields of every rank, sorted by global id, on the root rank
        (collective): positions, temperatures, labels, and every effect's output fields."""
        comm = sim.comm
        gid = sim.particles.gid[: sim.particles.n_owned]
        out = {}
        for name, values in self.field_arrays(sim).items():
            g, v = comm.gather_by_gid(gid, values)
            out[name] = v
            out["gid"] = g
        return out if comm.is_root else None

    def fields_bytes(self, sim) -> int:
        """The bytes of ``fields.npz``, about (collective)."""
        n = sim.particles.n_owned
        local = sum(a.nbytes for a in self.field_arrays(sim).values()) + 8 * n
        return sim.comm.sum(local) + 4096

    def field_arrays(self, sim) -> dict:
        """This rank's owned fields, by name (:meth:`gather_fields`)."""
        n = sim.particles.n_owned
        arrays = {"position": sim.particles.positions[:n],
                  "temperature": sim.temperature(sim.field)[:n], "label": self.case.label[:n],
                  "volume": sim.particles.volume[:n]}
        if sim.state_change is not None:  # the state variable (the enthalpy), K
            arrays["state"] = sim.field[:n]
        for effect in sim.effects:
            arrays.update(effect.output_fields())
        if "removed_time" not in arrays:  # no removal: nothing was removed, ever
            arrays["removed_time"] = np.full(n, np.nan)
        return arrays

    def summary(self, sim, series, loop_time) -> dict:
        """The run summary (same on every rank): the last diagnostics row and the run's
        totals, extremes, conditioning, stability, timings and active effects."""
        case = self.case
        comm = sim.comm
        last = series.rows[-1] if series.rows else {}
        op = sim.operator.summary()
        cond_stats = conditioning(sim.operator, comm)
        timers = {name: comm.max(value) for name, value in sorted(sim.timers.items())}
        communication = {name: comm.max(value) for name, value in sorted(comm.timers.items())}
        num = case.config.numerics
        return {
            "scheme": num.scheme, "surface_scheme": num.surface_scheme,
            "coupling": sim.operator.coupling, "kernel": num.kernel, "h_over_dx": num.h_over_dx, "dx": case.lattice.dx, "integrator": num.integrator,
            "particles": comm.sum(sim.particles.n_owned), "ranks": comm.size,
            "steps": sim.step_index, "dt": sim.dt, "t_end": sim.t,
            "effects": [e.name for e in sim.effects],
            **({"beam": case.beam} if case.beam is not None else {}),
            **({"workpiece": case.workpiece.describe()} if case.workpiece.solid else {}),
            "removed_volume_pct": last.get("removed_volume_pct", 0.0),
            "full_penetration": bool(last.get("full_penetration", 0)),
            "penetration_time": self.penetration_time,
            "penetration_depth": last.get("penetration_depth", 0.0),
            "max_temperature": last.get("max_temperature",
                                        case.config.material.initial_temperature),
            "labels": {labels.NAMES[k]: last.get(f"n_{labels.NAMES[k]}", 0)
                       for k in sorted(labels.NAMES)},
            "energy": {k: last.get(k, 0.0) for k in ("absorbed", "lost", "stored", "removed_energy",
                                                     "residual", "relative_residual")},
            "extremes": dict(self.extremes),
            "stability": sim.stability,
            "conditioning": cond_stats,
            "fallback_rows": comm.sum(op["fallback"]),
            "template_rows": comm.sum(op["template_rows"]),
            "pse_blend": sim.operator.blend,
            "surface_rows": comm.sum(op["surface_rows"]),
            "nnz": comm.sum(op["nnz"]),
            "time": {**case.setup_times, "loop": loop_time, "per_effect": timers,
                     "communication": communication},
        }

    def state(self) -> dict:
        return {"penetration_time": self.penetration_time, "extremes": self.extremes}

    def restore(self, state: dict) -> None:
        self.penetration_time = float(state["penetration_time"])
        self.extremes.update(state["extremes"])


def beam_radius(config) -> float:
    """The beam radius of the scene's laser (the seed's when it has none): the removed
    volume is given as a share of the beam's cylinder through the sheet."""
    from psph.config.effects.laser import LaserParams

    laser = config.effects.laser
    return laser.beam_radius if laser is not None else LaserParams().beam_radius


def beam_line(beam) -> list:
    """``beam: ... W absorbed on the intact face``, with what the profile carries over a
    whole plane (``a_L P_L``, or half of it as printed); none without a laser."""
    if beam is None:
        return []
    carried = beam["profile_W"]
    of = "a uniform flux" if carried is None else f"the profile carries {carried:.4g} W"
    return [f"beam: {beam['intact_face_W']:.4g} W absorbed on the intact face ({of})"]


def format_summary(name: str, s: dict, out_dir: str) -> str:
    """The summary of a sheet run for a person."""
    e = s["energy"]
    t = s["time"]
    lab = s["labels"]
    pen = (f"yes, at {s['penetration_time'] * 1e6:.2f} us" if s["full_penetration"] else "no")
    per_effect = ", ".join(f"{k} {v:.3f}" for k, v in t["per_effect"].items())
    cond = s["conditioning"] or {}
    lines = [
        f"{name}: {s['scheme']} inside, {s['surface_scheme']} on surfaces, {s['kernel']}, "
        f"h = {s['h_over_dx']} dx, dx = {s['dx'] * 1e6:.4g} um, {s['integrator']}, "
        f"{s['ranks']} rank(s)",
        f"  particles {s['particles']}, steps {s['steps']} of {s['dt'] * 1e6:.4g} us to "
        f"{s['t_end'] * 1e6:.4g} us; chi {s['stability']['chi']} (stable up to "
        f"{s['stability']['chi_stable']:.3g})",
        f"  effects: {', '.join(s['effects']) or 'none (conduction only)'}",
        *(f"  {line}" for line in beam_line(s.get("beam"))),
        *_part_line(s.get("workpiece")),
        f"  removed volume {s['removed_volume_pct']:.2f} % of the beam cylinder; "
        f"full penetration: {pen}; depth {s['penetration_depth'] * 1e6:.2f} um",
        f"  max T {s['max_temperature']:.1f} K; labels: interior {lab['interior']}, wall "
        f"{lab['wall']}, surface {lab['surface']}, removed {lab['removed']}",
        f"  energy: absorbed {e['absorbed']:.6g} J = stored {e['stored']:.6g} + lost "
        f"{e['lost']:.6g} + removed {e['removed_energy']:.6g} + residual {e['residual']:.3g} "
        f"(relative {e['relative_residual']:.2e})",
        f"  conditioning: fallback rows {s['fallback_rows']}, template rows "
        f"{s.get('template_rows', 0)}, cond max "
        f"{cond.get('max', float('nan')):.3g}, median {cond.get('median', float('nan')):.3g}",
        f"  time: setup {t['setup']:.3f} s (neighbours {t['neighbors']:.3f}, weights "
        f"{t['weights']:.3f}), loop {t['loop']:.3f} s ({per_effect})",
    ]
    if "memory" in s:
        m = s["memory"]
        lines.append(f"  memory: peak {m['total_gb']:.2f} GB over all ranks (per rank "
                     f"{', '.join(f'{r:.2f}' for r in m['peak_rss_gb'])} GB)")
    if out_dir:
        lines.append(f"  output: {out_dir}/ (diagnostics.csv, summary.json, fields.npz)")
    return "\n".join(lines)


def _part_line(w) -> list:
    if not w:
        return []
    flipped = ", normals flipped outward" if w["flipped"] else ""
    return [f"  part: {Path(w['source']).name}{flipped}; surface {w['area'] * 1e12:.6g} um^2, "
            f"{w['unsampled_area'] / w['area'] * 100:.2g} % of it on no particle"]


@njit(cache=True)
def _statistics(state, temperature, previous, label, heat_capacity, volume, positions, ijk, n,
                t0, top, bottoms, nx, when):
    """Local sums and extremes of a step: the stored energy from the state variable, the
    temperature range and the one-step rise of the state over the live particles, and the
    earliest removal time of a particle at the bottom of its column (``when``: removal
    times, nan for none; an empty array: none kept)."""
    removed_volume = 0.0
    counts = np.zeros(4)
    stored = 0.0
    full = 0.0
    max_t = -np.inf
    min_t = np.inf
    depth = 0.0
    rise = 0.0
    through = np.inf
    for i in range(n):
        lab = label[i]
        counts[lab] += 1.0
        if lab == REMOVED:
            removed_volume += volume[i]
            depth = max(depth, top - positions[i, 2])
            if ijk[i, 2] == bottoms[ijk[i, 0] + nx * ijk[i, 1]]:
                full = 1.0
                if when.shape[0] and when[i] == when[i]:
                    through = min(through, when[i])
            continue
        u = state[i]
        t = temperature[i]
        stored += heat_capacity[i] * (u - t0)
        max_t = max(max_t, t)
        min_t = min(min_t, t)
        rise = max(rise, u - previous[i])
    return (removed_volume, counts[0], counts[1], counts[2], counts[3], stored, full, max_t,
            min_t, depth, rise, through)

"""A heated sheet: conduction plus the effects a scene names (case ``sheet``).

This is the seed's laser-drilling model (section 2, 3.2 and 4.2; ``docs/laser-model.md``)
and, with other effects, its verification cases: the flat plate under a uniform flux,
a cooling hot box. The sheet ``[0, lx] x [0, ly] x [0, lz]`` (SI units) carries a
node-centred lattice; the top face is ``z = lz`` and the beam points down -z.

One step (:meth:`Simulation.step`):

1. the integrator advances ``T`` with ``dT/dt = alpha lap(T) + sum of the sources``
   (halo exchange inside every rate evaluation);
2. the watchdog checks every live particle (finite, within the bounds);
3. update effects run (removal: labels, rows rebuilt; sources refresh their lists);
4. the diagnostics are reduced over ranks and appended to the time series.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
import time as _time
from collections import defaultdict
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from numba import njit

from psph import checks, effects, labels, spectrum
from psph.diagnostics import EnergyLedger, TimeSeries
from psph.effects.laser import LaserParams
from psph.effects.losses import ConvectionParams, RadiationParams
from psph.effects.removal import RemovalParams
from psph.integrate import INTEGRATORS, diffusion_time_step, make_integrator, plan_steps
from psph.kernels import KERNELS, SUPPORT_FACTOR
from psph.lattice import Lattice
from psph.log import logger
from psph.neighbors import build_neighbor_list
from psph.operator import DEFAULT_COND_LIMIT, assemble_operator, conditioning, share_template
from psph.parallel import distribute_lattice
from psph.parallel.decomposition import VOLUMES
from psph.schemes import SCHEMES
from psph.schemes.stability import ONE_SIDED_SCHEMES, near_faces, untreated_modes

WALLS = ("mirror", "one_sided")
MAX_STEPS = 10_000_000
TRUNCATED_ROWS = ("surface_scheme", "scheme")
STABILITY_ESTIMATES = ("power", "gershgorin")


class SetupError(ValueError):
    """A scene that parses but cannot run (raised on every rank at once)."""


class WatchdogError(RuntimeError):
    """The run produced a non-finite or out-of-bounds temperature."""


# --- the scene's sections -----------------------------------------------------------
@dataclass(frozen=True)
class Domain:
    """``[domain]``: the sheet and its lattice spacing, in m (seed section 4.2)."""

    dx: float
    lx: float = 100e-6
    ly: float = 200e-6
    lz: float = 150e-6

    def __post_init__(self):
        checks.positive("domain", self, "dx", "lx", "ly", "lz")
        try:
            self.lattice()
        except ValueError as exc:
            raise ValueError(f"domain.{exc}") from None

    def lattice(self) -> Lattice:
        return Lattice((0.0, 0.0, 0.0), (self.lx, self.ly, self.lz), self.dx)


@dataclass(frozen=True)
class Material:
    """``[material]``: stainless steel SS 316L (seed table 2), SI units."""

    density: float = 7950.0  # kg/m^3
    heat_capacity: float = 470.0  # J/(kg K)
    conductivity: float = 20.0  # W/(m K)
    initial_temperature: float = 300.0  # T_0, K
    melting_temperature: float = 1723.0  # T_m, K

    def __post_init__(self):
        checks.positive("material", self, "density", "heat_capacity", "conductivity")
        checks.temperature("material", self, "initial_temperature", "melting_temperature")
        if not self.melting_temperature > self.initial_temperature:
            raise ValueError(
                f"material.melting_temperature = {self.melting_temperature!r} K must be above "
                f"material.initial_temperature = {self.initial_temperature!r} K"
            )

    @property
    def diffusivity(self) -> float:
        return self.conductivity / (self.density * self.heat_capacity)


@dataclass(frozen=True)
class Numerics:
    """``[numerics]``: the Laplacian, the time step and the boundary treatment."""

    scheme: str = "FMFS"  # interior rows
    kernel: str = "wendland_quintic"
    h_over_dx: float = 1.5
    integrator: str = "euler"
    chi: float = 0.25  # dt = chi dx^2 / alpha (seed eq. 4)
    surface_scheme: str = "PSE"  # wall and laser-surface rows (the seed's choice)
    volumes: str = "cell"  # "cell": face particles carry the part of their cell in the box
    walls: str = "mirror"  # box faces reflect (mirror images); "one_sided": they do not
    truncated_rows: str = "surface_scheme"  # rows that lose a neighbour to removal: or "scheme"
    stabilise: bool = True  # blend PSE into schemes whose lattice stencil has growing modes
    cond_limit: float = DEFAULT_COND_LIMIT
    accept_unstable: bool = False  # run even if chi is above the stability limit
    auto_chi: bool = False  # lower chi to the stability limit instead of refusing to run
    template: bool = True  # bulk rows share one template row's weights (a faster product)
    stability_estimate: str = "power"  # or "gershgorin": how chi_stable is found
    rkc_stages: int = 0  # integrator "rkc": stages a step; 0: the fewest stable ones

    def __post_init__(self):
        s = "numerics"
        object.__setattr__(self, "scheme", str(self.scheme).upper())
        object.__setattr__(self, "surface_scheme", str(self.surface_scheme).upper())
        object.__setattr__(self, "kernel", str(self.kernel).lower())
        object.__setattr__(self, "integrator", str(self.integrator).lower())
        checks.choice(s, "scheme", self.scheme, SCHEMES)
        checks.choice(s, "surface_scheme", self.surface_scheme, SCHEMES)
        checks.choice(s, "kernel", self.kernel, tuple(KERNELS))
        checks.choice(s, "integrator", self.integrator, tuple(INTEGRATORS))
        checks.choice(s, "volumes", self.volumes, VOLUMES)
        checks.choice(s, "walls", self.walls, WALLS)
        checks.choice(s, "truncated_rows", self.truncated_rows, TRUNCATED_ROWS)
        checks.choice(s, "stability_estimate", self.stability_estimate, STABILITY_ESTIMATES)
        if self.walls == "mirror" and self.volumes != "cell":
            raise ValueError(
                f"numerics.walls = 'mirror' needs numerics.volumes = 'cell' (a face particle "
                f"carries half its cell, its image the other half), got {self.volumes!r}; "
                f"use walls = 'one_sided' with volumes = {self.volumes!r}"
            )
        checks.positive(s, self, "h_over_dx", "chi", "cond_limit")
        if not (isinstance(self.rkc_stages, int) and not isinstance(self.rkc_stages, bool)
                and (self.rkc_stages == 0 or self.rkc_stages >= 2)):
            raise ValueError(
                f"numerics.rkc_stages = {self.rkc_stages!r}: use 0 (the fewest stages that "
                f"are stable at numerics.chi) or a whole number of at least 2"
            )
        if not self.h_over_dx > 0.5:
            raise ValueError(
                f"numerics.h_over_dx = {self.h_over_dx!r} gives a support 2h of at most dx: "
                f"no particle would have a neighbour; use h_over_dx > 0.5 (the seed uses "
                f"1, 1.25 and 1.5)"
            )


@dataclass(frozen=True)
class Time:
    """``[time]``: the run goes from 0 to ``end`` (s); the last step lands on it."""

    end: float = 150e-6

    def __post_init__(self):
        checks.positive("time", self, "end")


@dataclass(frozen=True)
class Output:
    """``[output]``: where files go (``""``: nowhere; ``--out DIR`` sets it)."""

    dir: str = ""
    fields: bool = True  # write the final fields (fields.npz)
    interval: float = 0.0  # s between HDF5 snapshots (fields/*.h5 + fields.xdmf); 0: none
    checkpoint_every: int = 0  # steps between checkpoints (checkpoints/); 0: none

    def __post_init__(self):
        checks.non_negative("output", self, "interval", "checkpoint_every")


@dataclass(frozen=True)
class Parallel:
    """``[parallel]``: the slab axis. Beam columns must stay on one rank: x or y."""

    slab_axis: int = 1

    def __post_init__(self):
        checks.choice("parallel", "slab_axis", self.slab_axis, (0, 1))


@dataclass(frozen=True)
class Watchdog:
    """``[watchdog]``: physical bounds of a live particle's temperature, K."""

    min_temperature: float = 0.0
    max_temperature: float = 1.0e5

    def __post_init__(self):
        if not self.max_temperature > self.min_temperature >= 0.0:
            raise ValueError(
                f"watchdog bounds [{self.min_temperature!r}, {self.max_temperature!r}] K must "
                f"satisfy 0 <= min_temperature < max_temperature"
            )


@dataclass(frozen=True)
class Effects:
    """``[effects.*]``: the effects this scene switches on (absent = never built)."""

    laser: LaserParams | None = None
    convection: ConvectionParams | None = None
    radiation: RadiationParams | None = None
    removal: RemovalParams | None = None

    def named(self) -> dict:
        return {k: v for k, v in asdict_shallow(self).items() if v is not None}


def asdict_shallow(obj) -> dict:
    return {f: getattr(obj, f) for f in obj.__dataclass_fields__}


@dataclass(frozen=True)
class Sheet:
    """A whole ``sheet`` scene."""

    domain: Domain
    material: Material = field(default_factory=Material)
    numerics: Numerics = field(default_factory=Numerics)
    time: Time = field(default_factory=Time)
    effects: Effects = field(default_factory=Effects)
    output: Output = field(default_factory=Output)
    parallel: Parallel = field(default_factory=Parallel)
    watchdog: Watchdog = field(default_factory=Watchdog)

    def __post_init__(self):
        laser = self.effects.laser
        d = self.domain
        if laser is not None and not (abs(laser.offset_x) <= d.lx / 2
                                      and abs(laser.offset_y) <= d.ly / 2):
            raise ValueError(
                f"effects.laser.offset_x, offset_y = ({laser.offset_x!r}, {laser.offset_y!r}) m "
                f"put the beam axis off the top face; they must lie within +-lx/2 = "
                f"+-{d.lx / 2!r} and +-ly/2 = +-{d.ly / 2!r}"
            )
        if laser is not None and laser.start >= self.time.end:
            raise ValueError(
                f"effects.laser.start = {laser.start!r} s is not before time.end = "
                f"{self.time.end!r} s: the pulse would never be on"
            )


SECTIONS = {
    "domain": Domain, "material": Material, "numerics": Numerics, "time": Time,
    "output": Output, "parallel": Parallel, "watchdog": Watchdog,
}
"""Plain sections of a ``sheet`` scene; ``[effects.NAME]`` tables come from
:func:`psph.effects.parameter_classes`."""


# --- the simulation -----------------------------------------------------------------
class Simulation:
    """Set up once (lattice, neighbours, weights, effects), then :meth:`step`.

    ``field`` holds the owned temperatures, then the ghosts'. Between steps the ghosts
    are current (set-up, every step's end and a restart see to it), and the first rate
    evaluation of a step relies on it: code that writes ``field[:n_owned]`` from outside
    on several ranks must call ``halo.update(field)`` before the next :meth:`step`.
    """

    def __init__(self, config: Sheet, comm):
        self.config = config
        self.comm = comm
        self.timers = defaultdict(float)
        comm.barrier()
        t_start = _time.perf_counter()
        num, mat = config.numerics, config.material
        self.lattice = lattice = config.domain.lattice()
        self.dx = dx = config.domain.dx
        self.kernel = num.kernel
        h = num.h_over_dx * dx
        radius = SUPPORT_FACTOR * h
        self.particles, self.halo, _ = distribute_lattice(
            lattice, comm, config.parallel.slab_axis, radius, num.volumes)
        p = self.particles
        n = p.n_owned
        self.ijk = np.ascontiguousarray(lattice.indices(p.gid).astype(np.int32))
        self.label = labels.initial_labels(self.ijk, lattice.counts)
        t_lattice = _time.perf_counter()
        # one-sided walls: the rows of a scheme that grows there get the surface scheme
        self.one_sided_rows = np.zeros(n, dtype=np.bool_)
        if num.walls == "one_sided" and num.scheme in ONE_SIDED_SCHEMES:
            self.one_sided_rows = near_faces(p.positions[:n], lattice.lo, lattice.hi, radius,
                                             dx)
        neighbors = build_neighbor_list(p.positions, n, radius, p.gid)
        t_neighbors = _time.perf_counter()
        self.operator = assemble_operator(
            p.positions, p.volume, neighbors, num.scheme, num.kernel, h, dx,
            cond_limit=num.cond_limit,
            surface_rows=self.surface_flags(np.arange(n)),
            surface_scheme=num.surface_scheme,
            mirror=(lattice.lo, lattice.hi) if num.walls == "mirror" else None,
            stabilise=num.stabilise,
        )
        del neighbors
        if num.template:
            self._share_template()
        t_weights = _time.perf_counter()
        warning = untreated_modes(num.scheme, num.kernel, num.h_over_dx, "lattice",
                                  num.stabilise,  # one-sided walls: their rows get this
                                  num.surface_scheme if num.walls == "one_sided" else None)
        if warning and comm.is_root:  # the same on every rank: say it once
            logger(comm).warning(warning)

        self.alpha = mat.diffusivity
        self.melting_temperature = mat.melting_temperature
        self.initial_temperature = mat.initial_temperature
        self.heat_capacity = mat.density * mat.heat_capacity * p.volume[:n]
        self.stability = self._stability()
        self.steps, self.dt = plan_steps(0.0, config.time.end, diffusion_time_step(
            self.stability["chi"], dx, self.alpha))
        if self.steps > MAX_STEPS:
            raise SetupError(
                f"time.end = {config.time.end!r} s needs {self.steps} steps of {self.dt:.3g} s "
                f"(chi = {self.stability['chi']!r}), more than {MAX_STEPS}; raise numerics.chi "
                f"or shorten time.end"
            )
        self.field = np.full(p.n_local, mat.initial_temperature)
        self.previous = np.empty(n)
        self.removed_time = np.full(n, np.nan)
        self.removed_temperature = np.full(n, np.nan)
        self.ledger = EnergyLedger()
        self.changed = np.zeros(n, dtype=np.bool_)  # owned rows whose support changed
        self.integrator = make_integrator(num.integrator, n, p.n_local,
                                          self.stability["stages"] or 0)
        self.effects = effects.build(config.effects.named(), self)
        self.sources = [e for e in self.effects if e.kind == "source"]
        self.updates = [e for e in self.effects if e.kind == "update"]
        self._stage_power = []
        self._rebuilt_bound = 0.0
        self.step_index = 0
        self.t = 0.0
        self.penetration_time = math.nan
        self.extremes = {"min_temperature": math.inf, "max_temperature": -math.inf,
                         "max_step_rise": 0.0}
        comm.barrier()
        t_end = _time.perf_counter()
        self.setup_times = {
            "lattice": comm.max(t_lattice - t_start),
            "neighbors": comm.max(t_neighbors - t_lattice),
            "weights": comm.max(t_weights - t_neighbors),
            "setup": comm.max(t_end - t_start),
        }

    def surface_flags(self, rows, truncated=None) -> np.ndarray:
        """Which of the owned ``rows`` are assembled with the surface scheme: WALL and
        SURFACE labels, rows on one-sided supports at the walls (``walls = "one_sided"``)
        and, given the removal's ``truncated`` mask, rows whose support lost a particle.
        The one rule for set-up, removal and checkpoint restore."""
        flags = labels.is_surface(self.label[rows]) | self.one_sided_rows[rows]
        if truncated is not None:
            flags |= truncated[rows]
        return flags

    # --- setup helpers ---------------------------------------------------------------
    def _share_template(self) -> int:
        """Give the operator, on every rank, the weights of the row at the centre of the
        lattice as its template (:func:`psph.operator.share_template`); return the
        global number of rows that join it. Collective."""
        return share_template(self.operator, centre_row(self.ijk[: self.particles.n_owned],
                                                        self.lattice.counts), self.comm)

    def _stability(self) -> dict:
        """The largest stable ``chi`` of the integrator for this operator
        (:func:`psph.spectrum.spectral_bounds`: the power method, capped by the Gershgorin
        bound; ``numerics.stability_estimate = "gershgorin"`` uses the bound alone)."""
        num = self.config.numerics
        st, problem = spectrum.stable_chi(
            self.operator, self.halo, self.comm, self.particles.gid, num, self.dx,
            f"this operator ({num.scheme}/{num.surface_scheme}, {num.kernel}, "
            f"h = {num.h_over_dx} dx)", keys="numerics.")
        if problem:
            raise SetupError(problem)
        return st

    def rebuilt_rows_bound(self, local_bound):
        """Record the Gershgorin bound of rows just rebuilt on this rank (local).

        A rebuilt row can have a larger bound than any row at set-up (a corrected scheme
        on a support cut by the hole, ``numerics.truncated_rows = "scheme"``). The bound
        goes over ranks with the step's diagnostics; if the step is then no longer
        provably stable, the root rank warns once and the summary records it; the
        watchdog still stops a run that actually blows up.
        """
        self._rebuilt_bound = max(self._rebuilt_bound, float(local_bound))

    def _check_bound(self, bound):
        """A rebuilt row whose Gershgorin disc is larger than every row's at set-up may
        carry eigenvalues beyond the set-up spectrum: scale the spectral bound by the
        ratio (a heuristic; the watchdog stops a run that actually blows up)."""
        st = self.stability
        if bound <= st["gershgorin_bound"]:
            return
        st["spectral_bound"] *= bound / st["gershgorin_bound"]
        st["gershgorin_bound"] = bound
        st["chi_stable"] = st["stability_interval"] / (st["spectral_bound"] * self.dx**2)
        if st["chi"] > st["chi_stable"] and "unstable_from_step" not in st:
            st["unstable_from_step"] = self.step_index
            if self.comm.is_root:  # the same on every rank: say it once
                logger(self.comm).warning(
                    f"step {self.step_index}: rows rebuilt after removal lower the stability "
                    f"limit to chi <= {st['chi_stable']:.4g}, below chi = {st['chi']}")

    # --- the rate --------------------------------------------------------------------
    def rate(self, field, t, out):
        """``dT/dt`` of the owned particles into ``out`` (the integrators' callback)."""
        t0 = _time.perf_counter()
        if field is not self.field:  # the ghosts of self.field are current between steps
            self.halo.update(field)
        self.operator.apply(field, out, self.alpha)
        t1 = _time.perf_counter()
        self.timers["conduction"] += t1 - t0
        absorbed = 0.0
        lost = 0.0
        for effect in self.sources:
            power = effect.add_rate(field, t, out)
            if effect.ledger == "absorbed":
                absorbed += power
            else:
                lost += power
            t2 = _time.perf_counter()
            self.timers[effect.name] += t2 - t1
            t1 = t2
        self._stage_power.append((absorbed, lost))

    # --- one step --------------------------------------------------------------------
    def step(self) -> dict:
        """Advance one step; return this step's diagnostics row (the same on every rank).

        After the integrator's own halo exchanges (none for Euler, three for RK4), a
        step synchronises the ranks three times, four on a step that removes material:
        the halo exchange of the new field (so the updates see current ghosts, and the
        next step's first rate needs none), one sum of the watchdog flag with the
        updates' own figures, the label halo of a removal, and one reduction of the
        diagnostics.
        """
        n = self.particles.n_owned
        dt = self.dt
        t = self.step_index * dt
        self.previous[:] = self.field[:n]
        self._stage_power.clear()
        self.integrator.step(self.field, t, dt, self.rate)
        t0 = _time.perf_counter()
        self.halo.update(self.field)  # keeps the invariant that rate relies on
        self.timers["conduction"] += _time.perf_counter() - t0
        weights = self.integrator.weights
        absorbed = dt * sum(b * p[0] for b, p in zip(weights, self._stage_power))
        lost = dt * sum(b * p[1] for b, p in zip(weights, self._stage_power))
        self.step_index += 1
        self.t = t_new = self.step_index * dt
        wd = self.config.watchdog
        bad = _first_bad(self.field, self.label, n, wd.min_temperature, wd.max_temperature)
        figures = [[float(bad >= 0)]]
        for update in self.updates:
            t1 = _time.perf_counter()
            figures.append(update.local_figures(self.field))
            self.timers[update.name] += _time.perf_counter() - t1
        totals = self.comm.sum_array([x for part in figures for x in part])
        if totals[0] > 0:  # stop before removal acts on the bad field
            self._fail(bad)
        t1 = _time.perf_counter()  # the sum's wait for the slowest rank is no effect's
        removed_now = 0
        start = 1
        for update, part in zip(self.updates, figures[1:]):
            removed_now += update.after_step(self.field, t_new, totals[start : start + len(part)])
            start += len(part)
            t2 = _time.perf_counter()
            self.timers[update.name] += t2 - t1
            t1 = t2
        if removed_now:
            for source in self.sources:
                source.refresh(self.changed)
            self.changed[:] = False
            self.timers["refresh"] += _time.perf_counter() - t1
        return self._diagnostics(absorbed, lost)

    def _diagnostics(self, absorbed, lost) -> dict:
        """Reduce this step's figures over ranks (one sum and one max) into a row."""
        n = self.particles.n_owned
        top = self.lattice.hi[2]
        local = _statistics(self.field, self.previous, self.label, self.heat_capacity,
                            self.particles.volume, self.particles.positions, self.ijk, n,
                            self.initial_temperature, top)
        (removed_volume, n0, n1, n2, n3, stored, full_pen, max_t, min_t, depth, rise) = local
        sums, maxs = self.comm.sum_and_max(
            [removed_volume, n0, n1, n2, n3, stored, full_pen, absorbed, lost],
            [max_t, -min_t, depth, rise, self._rebuilt_bound])
        self._rebuilt_bound = 0.0
        self._check_bound(float(maxs[4]))
        self.ledger.absorbed += float(sums[7])
        self.ledger.lost += float(sums[8])
        lat = self.lattice
        cylinder = math.pi * self._beam_radius() ** 2 * (lat.hi[2] - lat.lo[2])
        full = sums[6] > 0
        if full and math.isnan(self.penetration_time):
            self.penetration_time = self.t
        ex = self.extremes
        ex["max_temperature"] = max(ex["max_temperature"], maxs[0])
        ex["min_temperature"] = min(ex["min_temperature"], -maxs[1])
        ex["max_step_rise"] = max(ex["max_step_rise"], maxs[3])
        stored = float(sums[5])
        return {
            "step": self.step_index,
            "time": self.t,
            "removed_volume_pct": 100.0 * sums[0] / cylinder,
            "penetration_depth": float(maxs[2]),
            "full_penetration": int(full),
            "max_temperature": float(maxs[0]),
            "min_temperature": float(-maxs[1]),
            "n_interior": int(sums[1]),
            "n_wall": int(sums[2]),
            "n_surface": int(sums[3]),
            "n_removed": int(sums[4]),
            "absorbed": self.ledger.absorbed,
            "lost": self.ledger.lost,
            "stored": stored,
            "removed_energy": self.ledger.removed,
            "residual": self.ledger.residual(stored),
            "relative_residual": self.ledger.relative_residual(stored),
            "absorbed_power": float(sums[7]) / self.dt,
            "lost_power": float(sums[8]) / self.dt,
            "wall_time": 0.0,
        }

    def _beam_radius(self) -> float:
        laser = self.config.effects.laser
        return laser.beam_radius if laser is not None else LaserParams().beam_radius

    def _fail(self, bad):
        """Name the first bad particle (on the lowest rank that has one) and raise on
        every rank. Collective: every rank re-evaluates the rates at the start of the
        failing step, term by term, so the message can show what produced the value."""
        n = self.particles.n_owned
        field = self.field
        failed = field[:n].copy()
        field[:n] = self.previous
        self.halo.update(field)
        parts = {"conduction": self.operator.apply(field, np.zeros(n), self.alpha)}
        for effect in self.sources:
            parts[effect.name] = np.zeros(n)
            effect.add_rate(field, self.t - self.dt, parts[effect.name])
        field[:n] = failed
        self.halo.update(field)
        message = self._describe(bad, parts) if bad >= 0 else None
        messages = [m for m in self.comm.allgather(message) if m]
        raise WatchdogError(messages[0])

    def _describe(self, i, parts) -> str:
        p = self.particles
        x = p.positions[i]
        rates = ", ".join(f"{name} {rate[i]:.6g} K/s" for name, rate in parts.items())
        wd = self.config.watchdog
        return (
            f"watchdog: step {self.step_index} (t = {self.t:.6g} s): particle gid "
            f"{int(p.gid[i])} at ({x[0]:.6g}, {x[1]:.6g}, {x[2]:.6g}) m, label "
            f"{labels.NAMES[int(self.label[i])]}, has T = {float(self.field[i]):.6g} K (it was "
            f"{float(self.previous[i]):.6g} K; bounds [{wd.min_temperature}, {wd.max_temperature}] K); "
            f"rates at the start of the step: {rates}"
        )


def centre_row(ijk, counts):
    """Local index of the particle at the lattice centre ``counts // 2``, or None."""
    hit = np.flatnonzero((ijk == np.asarray(counts) // 2).all(axis=1))
    return int(hit[0]) if hit.size else None


@njit(cache=True)
def _first_bad(field, label, n, lo, hi):
    """Index of the first live owned particle whose T is not finite or out of bounds."""
    for i in range(n):
        if label[i] == 3:
            continue
        t = field[i]
        if not (t >= lo and t <= hi):  # also catches NaN
            return i
    return -1


@njit(cache=True)
def _statistics(field, previous, label, heat_capacity, volume, positions, ijk, n, t0, top):
    removed_volume = 0.0
    counts = np.zeros(4)
    stored = 0.0
    full = 0.0
    max_t = -np.inf
    min_t = np.inf
    depth = 0.0
    rise = 0.0
    for i in range(n):
        lab = label[i]
        counts[lab] += 1.0
        if lab == 3:
            removed_volume += volume[i]
            depth = max(depth, top - positions[i, 2])
            if ijk[i, 2] == 0:
                full = 1.0
            continue
        t = field[i]
        stored += heat_capacity[i] * (t - t0)
        max_t = max(max_t, t)
        min_t = min(min_t, t)
        rise = max(rise, t - previous[i])
    return (removed_volume, counts[0], counts[1], counts[2], counts[3], stored, full, max_t,
            min_t, depth, rise)


# --- a whole run ----------------------------------------------------------------------
def run(config: Sheet, comm, keep_fields: bool = False, progress=None, restart=None) -> dict:
    """Set up and run ``config`` on ``comm``; every rank returns the same result.

    Returns ``{"summary": dict, "series": list of rows, "fields": dict or None}``;
    ``restart``: a checkpoint directory (``psph.io.checkpoint``) to continue from; the
    run then goes on from its step, on the same number of ranks.
    ``progress``: a callable ``(sim, row)`` called after every step, or True / False /
    None for the root rank's progress bar (None: on when stderr is a terminal).
    ``fields`` (gathered by global id, on the root rank only) holds ``gid``,
    ``position``, ``temperature``, ``label`` and ``removed_time`` when ``keep_fields``
    is set or the scene writes fields. With ``config.output.dir`` set, the root rank
    writes ``diagnostics.csv`` (every step), ``summary.json`` and ``fields.npz`` there;
    a watchdog failure writes ``failure.json`` and ``fields_at_failure.npz`` first,
    then raises :class:`WatchdogError` on every rank.
    """
    problem = comm.bcast(check_output_dir(config.output.dir) if comm.is_root else None)
    if problem:
        raise SetupError(problem)
    sim = Simulation(config, comm)
    state = None
    if restart is not None:
        from psph.io import checkpoint

        state = checkpoint.read_state(restart)
        checkpoint.restore(sim, restart, state)
    out_dir = Path(config.output.dir) if config.output.dir else None
    if out_dir is not None and comm.is_root:
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / "scene.json").write_text(json.dumps(scene_dict(config), indent=2))
    series = TimeSeries(out_dir / "diagnostics.csv" if out_dir is not None and comm.is_root
                        else None)
    for row in (state or {}).get("rows", []):
        series.append(row)
    snapshots = None
    if out_dir is not None and config.output.interval > 0:
        from psph.io.series import SnapshotSeries

        snapshots = SnapshotSeries(out_dir, comm, config.output.interval)
        if state is not None and state["snapshots"] is not None:
            snapshots.written = state["snapshots"]["written"]
            snapshots.next_time = state["snapshots"]["next_time"]
        else:
            snapshots.after_step(sim)
    every = config.output.checkpoint_every if out_dir is not None else 0
    if not callable(progress):
        from psph.progress import ProgressBar

        progress = ProgressBar(comm, sim.steps, progress)
    comm.barrier()
    t_loop = _time.perf_counter()
    try:
        for n in range(sim.step_index, sim.steps):
            row = sim.step()
            row["wall_time"] = _time.perf_counter() - t_loop
            series.append(row)
            if snapshots is not None:
                snapshots.after_step(sim, final=n == sim.steps - 1)
            if every and sim.step_index % every == 0 and sim.step_index < sim.steps:
                from psph.io.checkpoint import write_checkpoint

                write_checkpoint(out_dir, sim, series.rows, snapshots)
            if progress is not None:
                progress(sim, row)
    except WatchdogError as exc:
        getattr(progress, "close", lambda: None)()
        series.close()
        fields = gather_fields(sim)  # collective, like summarise: every rank calls both
        summary = summarise(sim, series, _time.perf_counter() - t_loop)
        summary["memory"] = peak_memory(comm)  # collective: before the root-only branch
        if out_dir is not None and comm.is_root:
            failure = {"error": str(exc), "step": sim.step_index, "time": sim.t,
                       "summary": summary}
            (out_dir / "failure.json").write_text(json.dumps(failure, indent=2, default=float))
            np.savez(out_dir / "fields_at_failure.npz", **fields)
        raise
    getattr(progress, "close", lambda: None)()
    comm.barrier()
    loop_time = _time.perf_counter() - t_loop
    series.close()
    summary = summarise(sim, series, loop_time)
    fields = None
    if keep_fields or (out_dir is not None and config.output.fields):
        fields = gather_fields(sim)
    summary["memory"] = peak_memory(comm)
    if out_dir is not None and comm.is_root:
        (out_dir / "summary.json").write_text(json.dumps(summary, indent=2, default=float))
        if config.output.fields:
            np.savez(out_dir / "fields.npz", **fields)
    return {"summary": summary, "series": series.rows, "fields": fields if keep_fields else None}


def gather_fields(sim) -> dict | None:
    """The owned fields of every rank, sorted by global id, on the root rank."""
    comm = sim.comm
    n = sim.particles.n_owned
    gid = sim.particles.gid[:n]
    out = {}
    for name, values in (("position", sim.particles.positions[:n]),
                         ("temperature", sim.field[:n]), ("label", sim.label[:n]),
                         ("removed_time", sim.removed_time)):
        g, v = comm.gather_by_gid(gid, values)
        out[name] = v
        out["gid"] = g
    return out if comm.is_root else None


def summarise(sim, series, loop_time) -> dict:
    """The run summary (same on every rank): the last diagnostics row and the run's
    totals, extremes, conditioning, stability, timings and active effects."""
    comm = sim.comm
    last = series.rows[-1] if series.rows else {}
    op = sim.operator.summary()
    cond_stats = conditioning(sim.operator, comm)
    timers = {name: comm.max(value) for name, value in sorted(sim.timers.items())}
    num = sim.config.numerics
    return {
        "scheme": num.scheme, "surface_scheme": num.surface_scheme, "kernel": num.kernel,
        "h_over_dx": num.h_over_dx, "dx": sim.dx, "integrator": num.integrator,
        "particles": comm.sum(sim.particles.n_owned), "ranks": comm.size,
        "steps": sim.step_index, "dt": sim.dt, "t_end": sim.t,
        "effects": [e.name for e in sim.effects],
        "removed_volume_pct": last.get("removed_volume_pct", 0.0),
        "full_penetration": bool(last.get("full_penetration", 0)),
        "penetration_time": sim.penetration_time,
        "penetration_depth": last.get("penetration_depth", 0.0),
        "max_temperature": last.get("max_temperature", sim.initial_temperature),
        "labels": {k: last.get(f"n_{k}", 0) for k in ("interior", "wall", "surface", "removed")},
        "energy": {k: last.get(k, 0.0) for k in ("absorbed", "lost", "stored", "removed_energy",
                                                  "residual", "relative_residual")},
        "extremes": dict(sim.extremes),
        "stability": sim.stability,
        "conditioning": cond_stats,
        "fallback_rows": comm.sum(op["fallback"]),
        "template_rows": comm.sum(op["template_rows"]),
        "pse_blend": sim.operator.blend,
        "surface_rows": comm.sum(op["surface_rows"]),
        "nnz": comm.sum(op["nnz"]),
        "time": {**sim.setup_times, "loop": loop_time, "per_effect": timers},
    }


def peak_memory(comm) -> dict:
    """Peak resident memory of every rank so far, in GB, and their sum (collective)."""
    import resource

    kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB on Linux
    ranks = comm.allgather(kib * 1024 / 1e9)
    return {"peak_rss_gb": [round(r, 3) for r in ranks], "total_gb": round(sum(ranks), 3)}


def scene_dict(config: Sheet) -> dict:
    """The scene as plain data (for ``scene.json`` and the summary)."""
    return asdict(config)


def check_output_dir(path: str) -> str | None:
    """Why ``output.dir = path`` cannot be written, or None if it can (creates nothing)."""
    if not path:
        return None
    p = Path(path).absolute()
    if p.exists() and not p.is_dir():
        return f"output.dir = {path!r} exists and is not a directory"
    parent = p
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        return f"output.dir = {path!r} cannot be created: {str(parent)!r} is not a directory"
    try:  # the only reliable test, also for root: write a probe file and remove it
        fd, probe = tempfile.mkstemp(prefix=".psph-probe-", dir=parent)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        return (f"output.dir = {path!r} cannot be written: {str(parent)!r} is not writable "
                f"({exc.strerror})")
    return None

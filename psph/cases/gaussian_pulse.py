"""The 3D Gaussian heat pulse (seed section 4.1; ``validation.md`` section 1).

Exact solution ``T(x, t) = (4 pi alpha t)^(-3/2) exp(-|x|^2 / (4 alpha t))``. The run
starts from the exact field at ``t0`` and ends exactly at ``tf``; the outer layer of
particles (on the faces of the cube) keeps its initial exact value, which is below
1e-19 at ``tf``.

**Numerical stability** (``docs/numerics.md``). The rows next to the fixed layer
have one-sided supports (:func:`psph.numerics.schemes.stability.near_faces`); there CSPM and ICSPM
have eigenvalues with a positive real part, up to the spectral radius itself, so
``boundary_rows = "PSE"`` (the default) assembles those rows of these two schemes
(:data:`psph.numerics.schemes.stability.ONE_SIDED_SCHEMES`) with PSE, as the laser case does its
surface rows; ``"scheme"`` keeps the run's scheme there. The other schemes keep their
own rows (they have no growing mode there). On a jittered cloud CSPM and ICSPM (and
RKPM, slowly) also grow in the bulk; ``stabilise`` (default on) blends FMFS into them
(:func:`psph.numerics.schemes.stability.blend_for`), on a regular lattice it blends PSE into the
schemes whose lattice stencil grows. The time step is checked against the operator's
spectrum (:func:`psph.numerics.spectrum.stable_chi`): a ``chi`` above the limit is refused
unless ``auto_chi`` (lower it to the limit) or ``accept_unstable`` is set.

**Error definition** (used everywhere in psph and its docs): with ``e_i = T_i -
T_exact(x_i, tf)`` over the *updated* particles (all but the outer layer),
``L2 = sqrt(mean(e_i^2))`` (an RMS) and ``Linf = max |e_i|``.
"""

from __future__ import annotations

import math

import numpy as np

from psph.cases.base import Case, register
from psph.cases import base
from psph.config.pulse import GaussianPulse
from psph.numerics.kernels import SUPPORT_FACTOR
from psph.numerics.conditioning import conditioning
from psph.numerics.schemes.stability import ONE_SIDED_SCHEMES, any_cut_support, near_faces
from psph.stepping.discretisation import Plan, Rows, build, discretise
from psph.stepping.simulation import Simulation

__all__ = ["GaussianPulse", "PulseCase", "exact", "run", "assemble", "BoundsSampler"]


def exact(positions, t, alpha=1.0):
    """The exact pulse at time ``t`` (seed eq. 25)."""
    r2 = np.einsum("ij,ij->i", positions, positions)
    return (4.0 * math.pi * alpha * t) ** -1.5 * np.exp(-r2 / (4.0 * alpha * t))


def plan(config: GaussianPulse) -> Plan:
    """The set-up of a pulse: the fixed outer layer, PSE on the one-sided rows."""
    num, lat = config.numerics, config.lattice
    a = lat.half_width
    jitter = lat.jitter

    def rows(particles) -> Rows:
        n = particles.n_owned
        radius = SUPPORT_FACTOR * num.h_over_dx * lat.dx
        updated = ~particles.on_face[:n]
        one_sided = (updated & (num.scheme in ONE_SIDED_SCHEMES)
                     & near_faces(particles.positions[:n], -a, a, radius, lat.dx, jitter))
        return Rows(active=updated, surface=one_sided if num.boundary_rows == "PSE" else None)

    one_sided = (num.scheme if num.boundary_rows == "scheme" and any_cut_support(
        SUPPORT_FACTOR * num.h_over_dx, 1.0, jitter) else None)
    return Plan(
        lattice=lat.lattice(), numerics=num, parallel=config.parallel,
        alpha=config.material.alpha, t_begin=config.time.t0, t_end=config.time.tf, rows=rows,
        what=(f"this operator ({num.scheme}, {num.kernel}, h = {num.h_over_dx} dx, "
              f"{lat.arrangement}, boundary rows {num.boundary_rows})"),
        cloud="lattice" if lat.arrangement == "regular" else "jittered",
        one_sided_scheme=one_sided, end_key="time.tf", dx_key="lattice.dx",
    )


def assemble(config: GaussianPulse, comm):
    """``(particles, halo, operator)`` of a pulse, as its case assembles them, without
    the stable step (for eigenvalue analyses; collective)."""
    particles, halo, operator, _ = discretise(plan(config), comm, check=False)
    return particles, halo, operator


@register
class PulseCase(Case):
    Config = GaussianPulse

    def simulation(self) -> Simulation:
        self.built = built = build(plan(self.config), self.comm)
        field = exact(built.particles.positions, self.config.time.t0,
                      self.config.material.alpha)
        self.sim = Simulation(built, field)
        return self.sim

    def observers(self, sim, keep_fields=False, progress=None) -> list:
        from psph.stepping.progress import ProgressBar

        self.keep_fields = keep_fields
        bar = progress if callable(getattr(progress, "after_step", None)) else ProgressBar(
            self.comm, sim.steps, progress, time_unit=(1.0, ""))
        return [bar, self]

    def finish(self, sim):
        """The result: the errors against the exact pulse at the end, and the set-up."""
        comm = self.comm
        cfg = self.config
        p = sim.particles
        n = p.n_owned
        op = sim.operator
        updated = ~p.on_face[:n]
        error = (sim.field[:n] - exact(p.positions[:n], cfg.time.tf, cfg.material.alpha))[updated]
        count = comm.sum(int(error.size))
        summary = op.summary()
        timings = self.built.timings
        result = {
            **cfg.flat(),
            "particles": comm.sum(n),
            "updated": count,
            "ranks": comm.size,
            "steps": sim.step_index,
            "dt": sim.dt,
            "t_end": sim.t,
            "L2": math.sqrt(comm.sum(float(np.dot(error, error))) / count),
            "Linf": comm.max(float(np.abs(error).max(initial=0.0))),
            "nnz": comm.sum(summary["nnz"]),
            "memory_operator": comm.sum(op.storage_bytes()),
            "memory_neighbors": comm.sum(self.built.neighbor_bytes),
            "fallback": comm.sum(summary["fallback"]),
            "cond_max": comm.max(summary["cond_max"]),
            "conditioning": conditioning(op, comm),
            "boundary_rows_pse": comm.sum(int(np.count_nonzero(op.surface))),
            "blend": op.blend,
            "blend_scheme": op.blend_scheme,
            "stability": sim.stability,
            "time_lattice": timings["lattice"],
            "time_neighbors": timings["neighbors"],
            "time_weights": timings["weights"],
            "time_stability": timings["stability"],
            "time_setup": timings["setup"],
            "time_loop": comm.max(sim.loop_time),
        }
        if self.keep_fields:
            result["gid"] = p.gid[:n].copy()
            result["temperature"] = sim.field[:n].copy()
            result["on_face"] = p.on_face[:n].copy()
        self.result = result

    def check_summary(self, sim) -> str:
        st = sim.stability
        return (f"valid gaussian_pulse scene; {self.comm.sum(sim.particles.n_owned)} "
                f"particles, {sim.steps} steps of {sim.dt:.4g}, chi {st['chi']} (stable up to "
                f"{st['chi_stable']:.4g})")

    def report(self, r: dict, scene_name: str) -> str:
        return (
            f"Gaussian pulse: {r['scheme']} {r['kernel']} h={r['h_over_dx']}dx dx={r['dx']} "
            f"{r['arrangement']} {r['integrator']} on {r['ranks']} rank(s)\n"
            f"  particles {r['particles']} (updated {r['updated']}; {r['boundary_rows_pse']} "
            f"one-sided rows with PSE), nnz {r['nnz']}, fallback {r['fallback']}, "
            f"blend {r['blend']:g} {r['blend_scheme'] if r['blend'] else ''}\n"
            f"  steps {r['steps']} (dt {r['dt']:.6g}, t_end {r['t_end']:.6g}); chi "
            f"{r['stability']['chi']} (stable up to {r['stability']['chi_stable']:.3g})\n"
            f"  L2 error {r['L2']:.4e}   Linf error {r['Linf']:.4e}\n"
            f"  time: setup {r['time_setup']:.3f} s (lattice {r['time_lattice']:.3f}, "
            f"neighbours {r['time_neighbors']:.3f}, weights {r['time_weights']:.3f}, "
            f"stable step {r['time_stability']:.3f}), "
            f"loop {r['time_loop']:.3f} s"
        )


class BoundsSampler:
    """Observer: the time, the minimum and maximum temperature, the energy ``sum_i V_i
    T_i`` and the count of non-finite values over all particles, at the start, every
    ``every`` steps and at the end (one collective each; for long runs that must stay
    bounded); a non-finite value ends the run there."""

    def __init__(self, every: int):
        self.every = int(every)
        self.history = {"t": [], "min": [], "max": [], "energy": [], "nonfinite": []}

    def start(self, sim):
        self._sample(sim)

    def after_step(self, sim, row):
        if sim.step_index % self.every == 0 or sim.step_index == sim.steps:
            self._sample(sim)
            if self.history["nonfinite"][-1]:
                sim.stopped = True

    def _sample(self, sim):
        n = sim.particles.n_owned
        own = sim.field[:n]
        finite = np.isfinite(own)
        volume = sim.particles.volume
        sums, maxs = sim.comm.sum_and_max(
            [float(np.dot(volume[:n][finite], own[finite])), float(n - np.count_nonzero(finite))],
            [-float(own[finite].min(initial=np.inf)), float(own[finite].max(initial=-np.inf))])
        for key, value in zip(("t", "min", "max", "energy", "nonfinite"),
                              (sim.t, -float(maxs[0]), float(maxs[1]), float(sums[0]),
                               int(sums[1]))):
            self.history[key].append(value)


def run(config: GaussianPulse, comm, keep_field: bool = False, bounds_every: int = 0) -> dict:
    """Run one pulse on ``comm``; every rank returns the same result dict.

    With ``keep_field`` the result also holds ``gid``, ``temperature`` and ``on_face``
    (the fixed layer) of this rank's owned particles. With ``bounds_every = m > 0`` it
    holds ``history`` (:class:`BoundsSampler`); a non-finite value ends the run there
    (``steps`` and ``t_end`` say where).
    """
    sampler = [BoundsSampler(bounds_every)] if bounds_every else []
    result = base.run(config, comm, keep_fields=keep_field, observers=sampler)
    if sampler:
        result["history"] = sampler[0].history
    return result

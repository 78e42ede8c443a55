"""The 3D Gaussian heat pulse (seed section 4.1; ``validation.md`` section 1).

Exact solution ``T(x, t) = (4 pi alpha t)^(-3/2) exp(-|x|^2 / (4 alpha t))``. The run
starts from the exact field at ``t0`` and ends exactly at ``tf``; the outer layer of
particles (on the faces of the cube) keeps its initial exact value, which is below
1e-19 at ``tf``.

**Numerical stability** (``docs/numerics.md``). The rows next to the fixed layer
have one-sided supports (:func:`psph.schemes.stability.near_faces`); there CSPM and ICSPM
have eigenvalues with a positive real part, up to the spectral radius itself, so
``boundary_rows = "PSE"`` (the default) assembles those rows of these two schemes
(:data:`psph.schemes.stability.ONE_SIDED_SCHEMES`) with PSE, as the laser case does its
surface rows; ``"scheme"`` keeps the run's scheme there. The other schemes keep their
own rows (they have no growing mode there). On a jittered
cloud CSPM and ICSPM (and RKPM, slowly) also grow in the bulk; ``stabilise`` (default
on) blends FMFS into them (:func:`psph.schemes.stability.blend_for`), on a regular
lattice it blends PSE into the schemes whose lattice stencil grows. The time step is checked against the
operator's spectrum (:func:`psph.spectrum.stable_chi`): a ``chi`` above the limit is
refused unless ``auto_chi`` (lower it to the limit) or ``accept_unstable`` is set.

**Error definition** (used everywhere in psph and its docs): with ``e_i = T_i - T_exact(x_i,
tf)`` over the *updated* particles (all but the outer layer), ``L2 = sqrt(mean(e_i^2))``
(an RMS) and ``Linf = max |e_i|``.
"""

from __future__ import annotations

import math

from dataclasses import asdict, dataclass

import numpy as np

from psph.conduction import Conduction
from psph import spectrum
from psph.integrate import INTEGRATORS, diffusion_time_step, make_integrator, plan_steps
from psph.kernels import SUPPORT_FACTOR, kernel_id
from psph.lattice import Lattice
from psph.neighbors import build_neighbor_list
from psph.operator import DEFAULT_COND_LIMIT, assemble_operator, conditioning
from psph.parallel import distribute_lattice
from psph.schemes import scheme_name
from psph.log import logger
from psph.schemes.stability import (ONE_SIDED_SCHEMES, any_cut_support, near_faces,
                                    untreated_modes)

ARRANGEMENTS = {"regular": 0.0, "jittered": 0.25}
BOUNDARY_ROWS = ("PSE", "scheme")
STABILITY_ESTIMATES = ("power", "gershgorin")


class UnstableStep(ValueError):
    """``chi`` is above the stability limit of the assembled operator (raised on every
    rank, with the same message)."""


@dataclass(frozen=True)
class GaussianPulse:
    """Parameters of one Gaussian-pulse run (defaults: the seed's set-up)."""

    scheme: str = "FMFS"
    kernel: str = "wendland_quintic"
    h_over_dx: float = 1.5
    dx: float = 0.25
    arrangement: str = "jittered"
    integrator: str = "rk4"
    chi: float = 0.25
    t0: float = 0.1
    tf: float = 0.3
    alpha: float = 1.0
    half_width: float = 5.0
    seed: int = 12345
    slab_axis: int = 0
    cond_limit: float = DEFAULT_COND_LIMIT
    boundary_rows: str = "PSE"  # rows within 2h of the fixed layer: PSE, or "scheme"
    stabilise: bool = True  # blend a stable scheme into schemes with growing modes
    stability_estimate: str = "power"  # or "gershgorin"
    accept_unstable: bool = False  # run even if chi is above the stability limit
    auto_chi: bool = False  # lower chi to the stability limit instead of refusing
    rkc_stages: int = 0  # RKC: 0 = the fewest stable at chi

    def __post_init__(self):
        object.__setattr__(self, "scheme", scheme_name(self.scheme))
        object.__setattr__(self, "integrator", str(self.integrator).lower())
        kernel_id(self.kernel)
        if self.arrangement not in ARRANGEMENTS:
            raise ValueError(
                f"unknown arrangement {self.arrangement!r}; choose one of {', '.join(ARRANGEMENTS)}"
            )
        for name, choices in (("boundary_rows", BOUNDARY_ROWS),
                              ("stability_estimate", STABILITY_ESTIMATES),
                              ("integrator", tuple(INTEGRATORS))):
            if getattr(self, name) not in choices:
                raise ValueError(f"unknown {name} {getattr(self, name)!r}; choose one of "
                                 f"{', '.join(choices)}")
        if self.rkc_stages != 0 and not (isinstance(self.rkc_stages, int) and self.rkc_stages >= 2):
            raise ValueError(f"rkc_stages must be 0 (automatic) or an integer >= 2, got "
                             f"{self.rkc_stages!r}")
        for name in ("h_over_dx", "dx", "chi", "t0", "alpha", "half_width"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)!r}")
        if not self.tf > self.t0:
            raise ValueError(f"tf = {self.tf!r} must be after t0 = {self.t0!r}")
        self.lattice()  # checks that dx divides the box

    def lattice(self) -> Lattice:
        a = self.half_width
        return Lattice((-a, -a, -a), (a, a, a), self.dx, ARRANGEMENTS[self.arrangement], self.seed)


def exact(positions, t, alpha=1.0):
    """The exact pulse at time ``t`` (seed eq. 25)."""
    r2 = np.einsum("ij,ij->i", positions, positions)
    return (4.0 * math.pi * alpha * t) ** -1.5 * np.exp(-r2 / (4.0 * alpha * t))


def setup(config: GaussianPulse, comm):
    """``(particles, halo, operator, marks)`` of a case on ``comm`` (collective): the
    distributed cloud and its assembled operator, with the treatments of the module
    docstring; ``marks``: the wall clock after the lattice, the neighbours and the
    weights, and the bytes of the (transient) neighbour list on this rank."""
    clock = comm.wtime
    h = config.h_over_dx * config.dx
    radius = SUPPORT_FACTOR * h
    particles, halo, _ = distribute_lattice(config.lattice(), comm, config.slab_axis, radius)
    t_lattice = clock()
    neighbors = build_neighbor_list(particles.positions, particles.n_owned, radius, particles.gid)
    t_neighbors = clock()
    n = particles.n_owned
    updated = ~particles.on_face[:n]
    a = config.half_width
    one_sided = (updated & (config.scheme in ONE_SIDED_SCHEMES)
                 & near_faces(particles.positions[:n], -a, a, radius, config.dx,
                              ARRANGEMENTS[config.arrangement]))
    operator = assemble_operator(
        particles.positions, particles.volume, neighbors, config.scheme, config.kernel, h,
        config.dx, active_rows=updated, cond_limit=config.cond_limit,
        surface_rows=one_sided if config.boundary_rows == "PSE" else None,
        stabilise=config.stabilise,
        cloud="lattice" if config.arrangement == "regular" else "jittered",
    )
    marks = {"lattice": t_lattice, "neighbors": t_neighbors, "weights": clock(),
             "neighbor_bytes": neighbors.ptr.nbytes + neighbors.col.nbytes}
    return particles, halo, operator, marks


def _bounds(field, volume, n, comm) -> tuple:
    """``(min T, max T, sum V T, non-finite count)`` over all owned particles
    (one collective; NaN-safe: the non-finite ones are counted, not compared)."""
    own = field[:n]
    finite = np.isfinite(own)
    sums, maxs = comm.sum_and_max(
        [float(np.dot(volume[:n][finite], own[finite])), float(n - np.count_nonzero(finite))],
        [-float(own[finite].min(initial=np.inf)), float(own[finite].max(initial=-np.inf))])
    return -float(maxs[0]), float(maxs[1]), float(sums[0]), int(sums[1])


def run(config: GaussianPulse, comm, keep_field: bool = False, bounds_every: int = 0) -> dict:
    """Run one case on ``comm``; every rank returns the same result dict.

    With ``keep_field`` the result also holds ``gid``, ``temperature`` and ``on_face``
    (the fixed layer) of this rank's owned particles. With ``bounds_every = m > 0`` it holds ``history``: the time,
    the minimum and maximum temperature, the energy ``sum_i V_i T_i`` and the count of
    non-finite values over all particles, at the start, every ``m`` steps and at the end
    (one collective each; for long runs that must stay bounded); a non-finite value
    ends the run there (``steps`` and ``t_end`` say where).
    """
    clock = comm.wtime
    comm.barrier()
    t_start = clock()
    particles, halo, operator, marks = setup(config, comm)
    t_lattice, t_neighbors, t_weights = marks["lattice"], marks["neighbors"], marks["weights"]
    # are there one-sided rows at all, and which scheme do they get?
    one_sided = (config.scheme if config.boundary_rows == "scheme" and any_cut_support(
        SUPPORT_FACTOR * config.h_over_dx, 1.0, ARRANGEMENTS[config.arrangement]) else None)
    warning = untreated_modes(config.scheme, config.kernel, config.h_over_dx,
                              "lattice" if config.arrangement == "regular" else "jittered",
                              config.stabilise, one_sided)
    if warning and comm.is_root:  # the same on every rank: say it once
        logger(comm).warning(warning)
    updated = ~particles.on_face[: particles.n_owned]
    stability, problem = spectrum.stable_chi(
        operator, halo, comm, particles.gid, config, config.dx,
        f"this operator ({config.scheme}, {config.kernel}, h = {config.h_over_dx} dx, "
        f"{config.arrangement}, boundary rows {config.boundary_rows})")
    if problem:
        raise UnstableStep(problem)
    t_stability = clock()

    field = exact(particles.positions, config.t0, config.alpha)
    steps, dt = plan_steps(config.t0, config.tf, diffusion_time_step(
        stability["chi"], config.dx, config.alpha))
    integrator = make_integrator(config.integrator, particles.n_owned, particles.n_local,
                                 stability["stages"] or 0)
    rate = Conduction(operator, halo, config.alpha)
    comm.barrier()
    t_loop = clock()
    t = config.t0
    n = particles.n_owned
    history = {"t": [], "min": [], "max": [], "energy": [], "nonfinite": []}

    def sample():
        for key, value in zip(("t", "min", "max", "energy", "nonfinite"),
                              (t, *_bounds(field, particles.volume, n, comm))):
            history[key].append(value)

    if bounds_every:
        sample()
    taken = 0
    for k in range(steps):
        integrator.step(field, t, dt, rate)
        taken = k + 1
        t = config.t0 + taken * dt
        if bounds_every and (taken % bounds_every == 0 or taken == steps):
            sample()
            if history["nonfinite"][-1]:
                break
    comm.barrier()
    t_end = clock()

    own = slice(0, particles.n_owned)
    error = (field[own] - exact(particles.positions[own], config.tf, config.alpha))[updated]
    count = comm.sum(int(error.size))
    summary = operator.summary()
    result = {
        **asdict(config),
        "particles": comm.sum(particles.n_owned),
        "updated": count,
        "ranks": comm.size,
        "steps": taken,
        "dt": dt,
        "t_end": t,
        "L2": math.sqrt(comm.sum(float(np.dot(error, error))) / count),
        "Linf": comm.max(float(np.abs(error).max(initial=0.0))),
        "nnz": comm.sum(summary["nnz"]),
        "memory_operator": comm.sum(sum(a.nbytes for a in (
            operator.ptr, operator.end, operator.col, operator.val, operator.template))),
        "memory_neighbors": comm.sum(marks["neighbor_bytes"]),
        "fallback": comm.sum(summary["fallback"]),
        "cond_max": comm.max(summary["cond_max"]),
        "conditioning": conditioning(operator, comm),
        "boundary_rows_pse": comm.sum(int(np.count_nonzero(operator.surface))),
        "blend": operator.blend,
        "blend_scheme": operator.blend_scheme,
        "stability": stability,
        "time_lattice": comm.max(t_lattice - t_start),
        "time_neighbors": comm.max(t_neighbors - t_lattice),
        "time_weights": comm.max(t_weights - t_neighbors),
        "time_stability": comm.max(t_stability - t_weights),
        "time_setup": comm.max(t_stability - t_start),
        "time_loop": comm.max(t_end - t_loop),
    }
    if bounds_every:
        result["history"] = history
    if keep_field:
        result["gid"] = particles.gid[own].copy()
        result["temperature"] = field[own].copy()
        result["on_face"] = particles.on_face[own].copy()
    return result



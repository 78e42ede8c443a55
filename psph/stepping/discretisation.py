"""The one set-up of every case: from a lattice and its numerics to a stepping-ready
discretisation.

:func:`build` runs the steps every case shares, in this order (collective):

1. refuse a scene whose memory estimate exceeds the machine's (:mod:`psph.numerics.memory`), or
   whose step count would exceed :data:`MAX_STEPS`, before allocating anything;
2. distribute the lattice over the ranks in slabs, with ghosts (:mod:`psph.parallel`);
3. let the case mark its rows (:attr:`Plan.rows`): which are updated, which get the
   surface scheme, which row's weights are the template;
4. build the neighbour lists and assemble the operator, with the stabilising blend
   decided here (:func:`psph.numerics.schemes.stability.blend_for`) and passed in as data, and
   the rows' sets (interior, surface, fixed) over owned and ghost particles, which the
   energy-exact coupling of cross pairs reads (:mod:`psph.numerics.coupling`);
5. share the template row (as the rows are assembled, or after the averaged
   conductances), warn of growing modes a run leaves in place;
6. find the stable step (:func:`psph.numerics.spectrum.stable_chi`), plan the steps so that the
   last lands on the end time, make the integrator.

A case says what differs in a :class:`Plan`; the result is a :class:`Discretisation`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from psph.numerics import memory
from psph.numerics import spectrum
from psph.numerics.coupling import average, growth_warning, resolve, row_sets
from psph.errors import SetupError, UnstableStep
from psph.numerics.integrate import diffusion_time_step, make_integrator, plan_steps
from psph.numerics.kernels import SUPPORT_FACTOR
from psph.log import logger
from psph.numerics.neighbours import build_neighbor_list
from psph.numerics.operator import assemble_operator, share_template
from psph.parallel import distribute_lattice
from psph.numerics.schemes.stability import blend_for, untreated_modes

MAX_STEPS = 10_000_000
"""The most time steps a run may take."""


@dataclass
class Rows:
    """The case's choice of rows (masks over the owned particles; None: the default)."""

    active: np.ndarray | None = None  # updated rows (None: all); the others stay fixed
    surface: np.ndarray | None = None  # rows assembled with the surface scheme
    template: int | None = None  # local index of the template row on the rank that owns it
    use_template: bool = False


@dataclass
class Plan:
    """What a case asks of the set-up."""

    lattice: object  # psph.numerics.lattice.Lattice
    numerics: object  # psph.config.common.Numerics (or a subclass)
    parallel: object  # psph.config.common.Parallel
    alpha: float  # thermal diffusivity, m^2/s
    t_begin: float
    t_end: float
    rows: Callable  # rows(particles) -> Rows, called after the distribution
    what: str  # the operator in words, for the stability message
    volumes: str = "full"
    surface_scheme: str = "PSE"
    mirror: tuple | None = None  # (lo, hi) of a box whose faces reflect
    cloud: str = "lattice"  # "lattice" or "jittered": which stabilising blend
    one_sided_scheme: str | None = None  # scheme of rows on one-sided supports (warning)
    keys: str = "numerics."  # prefix of the numerics keys in messages
    end_key: str = "time.end"  # the key of t_end, for messages
    dx_key: str = "domain.dx"  # the key of the lattice spacing, for messages
    diffusivity_ratio: float = 1.0  # the largest effective diffusivity over alpha (k(T), c(T))
    keep: object = None  # bool per lattice node (gid order): the nodes inside a part (None: all)
    source_stiffness: float = 0.0  # 1/s: the largest drop of the sources' rate per kelvin


@dataclass
class Discretisation:
    """The particles, halo and operator of a rank, the stable step and the integrator."""

    comm: object
    particles: object
    halo: object
    operator: object
    stability: dict
    steps: int
    dt: float
    integrator: object
    alpha: float
    t_begin: float
    neighbor_bytes: int
    timings: dict = field(default_factory=dict)  # seconds, max over ranks


def check_step_count(plan: Plan, chi: float) -> tuple[int, float]:
    """``(steps, dt)`` at ``chi``; :class:`SetupError` if more than :data:`MAX_STEPS`."""
    dx = plan.lattice.dx
    steps, dt = plan_steps(plan.t_begin, plan.t_end,
                           diffusion_time_step(chi, dx, plan.alpha * plan.diffusivity_ratio))
    if steps > MAX_STEPS:
        raise SetupError(
            f"{plan.end_key} = {plan.t_end!r} s needs {steps} steps of {dt:.3g} s (chi = "
            f"{chi!r}), more than {MAX_STEPS}; raise {plan.keys}chi or shorten "
            f"{plan.end_key}"
        )
    return steps, dt


def _per_plane(plan: Plan):
    """The particles in each lattice plane along the slab axis (None: every node is one)."""
    if plan.keep is None:
        return None
    nx, ny, nz = plan.lattice.counts
    axis = plan.parallel.slab_axis
    return plan.keep.reshape(nz, ny, nx).sum(axis=tuple(a for a in (0, 1, 2) if a != 2 - axis))


def discretise(plan: Plan, comm, check=True):
    """Steps 1 to 5 of the module docstring: ``(particles, halo, operator, marks)``
    (collective); ``marks`` has the wall clock after each step and the bytes of the
    (transient) neighbour list. ``check``: refuse hopeless scenes first."""
    num = plan.numerics
    comm.barrier()
    t_start = time.perf_counter()
    if check:
        check_step_count(plan, num.chi)  # auto_chi only lowers chi: refuse early if hopeless
        if plan.parallel.check_memory:
            memory.refuse_if_too_large(plan.lattice, num, comm, plan.parallel.slab_axis,
                                       plan.dx_key, per_plane=_per_plane(plan))
    dx = plan.lattice.dx
    h = num.h_over_dx * dx
    radius = SUPPORT_FACTOR * h
    try:
        particles, halo, _ = distribute_lattice(plan.lattice, comm, plan.parallel.slab_axis,
                                                radius, plan.volumes, plan.keep)
    except ValueError as exc:  # too many ranks for the planes: the same on every rank
        raise SetupError(f"parallel.slab_axis = {plan.parallel.slab_axis}: {exc}") from None
    rows = plan.rows(particles)
    t_lattice = time.perf_counter()
    neighbors = build_neighbor_list(particles.positions, particles.n_owned, radius,
                                    particles.gid, plan.lattice)
    neighbor_bytes = neighbors.nbytes
    t_neighbors = time.perf_counter()
    blend = (blend_for(num.scheme, num.kernel, num.h_over_dx, plan.cloud) if num.stabilise
             else None)
    n = particles.n_owned
    owned_sets = row_sets(rows.active, np.zeros(n, np.bool_) if rows.surface is None
                          else rows.surface)
    coupling = resolve(num.coupling, num)
    early = rows.use_template and coupling != "average"  # the template as rows are made
    operator = assemble_operator(
        particles.positions, particles.volume, neighbors, num.scheme, num.kernel, h, dx,
        active_rows=rows.active, cond_limit=num.cond_limit, surface_rows=rows.surface,
        surface_scheme=plan.surface_scheme, mirror=plan.mirror, blend=blend,
        coupling_rule=coupling,
        column_set=np.concatenate([owned_sets, halo.ghosts_of(owned_sets)]), consume=True,
        template=(rows.template, comm) if early else None,
    )
    del neighbors
    if operator.averaged:
        average(operator, halo, particles.volume, particles.gid)
    if rows.use_template and not early:
        share_template(operator, rows.template, comm)
    t_weights = time.perf_counter()
    warning = untreated_modes(num.scheme, num.kernel, num.h_over_dx, plan.cloud,
                              num.stabilise, plan.one_sided_scheme) or growth_warning(
                                  num.coupling, num)
    if warning and comm.is_root:  # the same on every rank: say it once
        logger(comm).warning(warning)
    marks = {"start": t_start, "lattice": t_lattice, "neighbors": t_neighbors,
             "weights": t_weights, "neighbor_bytes": neighbor_bytes}
    return particles, halo, operator, marks


def build(plan: Plan, comm) -> Discretisation:
    """Set up ``plan`` on ``comm`` (collective; raises the same error on every rank)."""
    num = plan.numerics
    particles, halo, operator, marks = discretise(plan, comm)
    shift = plan.source_stiffness / (plan.alpha * plan.diffusivity_ratio)
    stability, problem = spectrum.stable_chi(operator, halo, comm, particles.gid, num,
                                             plan.lattice.dx, plan.what, keys=plan.keys,
                                             shift=shift)
    if problem:
        raise UnstableStep(problem)
    steps, dt = check_step_count(plan, stability["chi"])
    integrator = make_integrator(num.integrator, particles.n_owned, particles.n_local,
                                 stability["stages"] or 0)
    t_end = time.perf_counter()
    timings = {
        "lattice": comm.max(marks["lattice"] - marks["start"]),
        "neighbors": comm.max(marks["neighbors"] - marks["lattice"]),
        "weights": comm.max(marks["weights"] - marks["neighbors"]),
        "stability": comm.max(t_end - marks["weights"]),
        "setup": comm.max(t_end - marks["start"]),
    }
    return Discretisation(comm, particles, halo, operator, stability, steps, dt, integrator,
                          plan.alpha, plan.t_begin, marks["neighbor_bytes"], timings)

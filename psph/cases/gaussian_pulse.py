"""The 3D Gaussian heat pulse (seed section 4.1; ``validation.md`` section 1).

Exact solution ``T(x, t) = (4 pi alpha t)^(-3/2) exp(-|x|^2 / (4 alpha t))``. The run
starts from the exact field at ``t0`` and ends exactly at ``tf``; the outer layer of
particles (on the faces of the cube) keeps its initial exact value, which is below
1e-19 at ``tf``.

**Error definition** (used everywhere in psph and its docs): with ``e_i = T_i - T_exact(x_i,
tf)`` over the *updated* particles (all but the outer layer), ``L2 = sqrt(mean(e_i^2))``
(an RMS) and ``Linf = max |e_i|``.
"""

from __future__ import annotations

import math

from dataclasses import asdict, dataclass

import numpy as np

from psph.conduction import Conduction
from psph.integrate import diffusion_time_step, make_integrator, plan_steps
from psph.kernels import SUPPORT_FACTOR, kernel_id
from psph.lattice import Lattice
from psph.neighbors import build_neighbor_list
from psph.operator import DEFAULT_COND_LIMIT, assemble_operator, conditioning
from psph.parallel import distribute_lattice
from psph.schemes import scheme_name

ARRANGEMENTS = {"regular": 0.0, "jittered": 0.25}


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

    def __post_init__(self):
        object.__setattr__(self, "scheme", scheme_name(self.scheme))
        kernel_id(self.kernel)
        if self.arrangement not in ARRANGEMENTS:
            raise ValueError(
                f"unknown arrangement {self.arrangement!r}; choose one of {', '.join(ARRANGEMENTS)}"
            )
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


def run(config: GaussianPulse, comm, keep_field: bool = False) -> dict:
    """Run one case on ``comm``; every rank returns the same result dict.

    With ``keep_field`` the result also holds ``gid`` and ``temperature`` of this
    rank's owned particles.
    """
    clock = comm.wtime
    comm.barrier()
    t_start = clock()
    h = config.h_over_dx * config.dx
    radius = SUPPORT_FACTOR * h
    lattice = config.lattice()
    particles, halo, _ = distribute_lattice(lattice, comm, config.slab_axis, radius)
    t_lattice = clock()
    neighbors = build_neighbor_list(particles.positions, particles.n_owned, radius, particles.gid)
    t_neighbors = clock()
    updated = ~particles.on_face[: particles.n_owned]
    operator = assemble_operator(
        particles.positions, particles.volume, neighbors, config.scheme, config.kernel, h,
        config.dx, active_rows=updated, cond_limit=config.cond_limit,
    )
    t_weights = clock()

    field = exact(particles.positions, config.t0, config.alpha)
    steps, dt = plan_steps(config.t0, config.tf, diffusion_time_step(config.chi, config.dx, config.alpha))
    integrator = make_integrator(config.integrator, particles.n_owned, particles.n_local)
    rate = Conduction(operator, halo, config.alpha)
    comm.barrier()
    t_loop = clock()
    t = config.t0
    for n in range(steps):
        integrator.step(field, t, dt, rate)
        t = config.t0 + (n + 1) * dt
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
        "steps": steps,
        "dt": dt,
        "t_end": t,
        "L2": math.sqrt(comm.sum(float(np.dot(error, error))) / count),
        "Linf": comm.max(float(np.abs(error).max(initial=0.0))),
        "nnz": comm.sum(summary["nnz"]),
        "fallback": comm.sum(summary["fallback"]),
        "cond_max": comm.max(summary["cond_max"]),
        "conditioning": conditioning(operator, comm),
        "time_lattice": comm.max(t_lattice - t_start),
        "time_neighbors": comm.max(t_neighbors - t_lattice),
        "time_weights": comm.max(t_weights - t_neighbors),
        "time_setup": comm.max(t_weights - t_start),
        "time_loop": comm.max(t_end - t_loop),
    }
    if keep_field:
        result["gid"] = particles.gid[own].copy()
        result["temperature"] = field[own].copy()
    return result



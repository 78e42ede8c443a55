"""Sections shared by every case: the numerics (one set of fields, one validation), the
output, the parallel layout and the watchdog.

A case that needs other numerics keys, or other defaults, subclasses :class:`Numerics`
(the laser sheet adds its surface treatment; the Gaussian pulse its boundary rows and
RK4 as the default integrator), so each key is declared and checked once.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from psph import require
from psph.numerics.coupling import COUPLINGS
from psph.numerics.integrate import INTEGRATORS
from psph.numerics.kernels import KERNELS
from psph.numerics.memory import neighbours
from psph.numerics.operator import DEFAULT_COND_LIMIT
from psph.numerics.schemes import SCHEMES

STABILITY_ESTIMATES = ("power", "gershgorin")

MAX_NEIGHBOURS = 1000
"""The most neighbours a particle may have: a lattice support of radius ``2h`` holds about
``(4/3) pi (2h/dx)^3`` of them. Above it a set-up spends minutes and gigabytes on
neighbour lists and weights that no scheme needs (the seed uses at most 113)."""

MAX_H_OVER_DX = 3.0
"""The largest ``numerics.h_over_dx``: ``(4/3) pi 6^3 = 905`` neighbours, within
:data:`MAX_NEIGHBOURS` (3.12 would exceed it)."""

MAX_RKC_STAGES = 1000
"""The most stages an RKC step may take (its stability interval is then ~650,000 times
Euler's; beyond it round-off, not the step, limits accuracy)."""


def neighbours_per_particle(h_over_dx: float) -> int:
    """Lattice neighbours of a bulk particle, about ``(4/3) pi (2 h / dx)^3``."""
    return int(round(neighbours(h_over_dx)))


@dataclass(frozen=True)
class Numerics:
    """``[numerics]``: the Laplacian, its stabilisation and the time step."""

    scheme: str = "FMFS"
    kernel: str = "wendland_quintic"
    h_over_dx: float = 1.5
    integrator: str = "euler"
    chi: float = 0.25  # dt = chi dx^2 / alpha (seed eq. 4)
    cond_limit: float = DEFAULT_COND_LIMIT  # worse correction matrices fall back to PSE
    stabilise: bool = True  # blend a stable scheme into schemes with growing modes
    stability_estimate: str = "power"  # or "gershgorin": how chi_stable is found
    accept_unstable: bool = False  # run even if chi is above the stability limit
    auto_chi: bool = False  # lower chi to the stability limit instead of refusing to run
    rkc_stages: int = 0  # integrator "rkc": stages a step; 0: the fewest stable ones
    coupling: str = "auto"  # "pairs": rows of two schemes share each pair's conductance
    # (energy-exact), "average": every pair the mean of its rows' conductances, "rows":
    # each row its own weights; "auto": pairs for BSH, PSE, FMFS, average for the others

    def __post_init__(self):
        s = "numerics"
        object.__setattr__(self, "scheme", str(self.scheme).upper())
        object.__setattr__(self, "kernel", str(self.kernel).lower())
        object.__setattr__(self, "integrator", str(self.integrator).lower())
        require.choice(s, "scheme", self.scheme, SCHEMES)
        require.choice(s, "kernel", self.kernel, tuple(KERNELS))
        require.choice(s, "integrator", self.integrator, tuple(INTEGRATORS))
        require.choice(s, "stability_estimate", self.stability_estimate, STABILITY_ESTIMATES)
        require.choice(s, "coupling", self.coupling, COUPLINGS)
        require.positive(s, self, "h_over_dx", "chi", "cond_limit")
        if not (isinstance(self.rkc_stages, int) and not isinstance(self.rkc_stages, bool)
                and (self.rkc_stages == 0 or 2 <= self.rkc_stages <= MAX_RKC_STAGES)):
            raise ValueError(
                f"numerics.rkc_stages = {self.rkc_stages!r}: use 0 (the fewest stages that "
                f"are stable at numerics.chi) or a whole number from 2 to {MAX_RKC_STAGES}"
            )
        if not self.h_over_dx > 0.5:
            raise ValueError(
                f"numerics.h_over_dx = {self.h_over_dx!r} gives a support 2h of at most dx: "
                f"no particle would have a neighbour; use h_over_dx > 0.5 (the seed uses "
                f"1, 1.25 and 1.5)"
            )
        if not self.h_over_dx <= MAX_H_OVER_DX:
            raise ValueError(
                f"numerics.h_over_dx = {self.h_over_dx!r} gives about "
                f"{neighbours_per_particle(self.h_over_dx):,} neighbours a particle; the "
                f"limit is h_over_dx <= {MAX_H_OVER_DX:g} (about "
                f"{neighbours_per_particle(MAX_H_OVER_DX):,} neighbours; the seed uses 1 to 1.5)"
            )


@dataclass(frozen=True)
class Parallel:
    """``[parallel]``: the slab axis of the decomposition, and the memory check."""

    AXES: ClassVar[tuple] = (0, 1, 2)

    slab_axis: int = 0
    check_memory: bool = True  # refuse a scene whose estimated memory exceeds the machine's

    def __post_init__(self):
        require.choice("parallel", "slab_axis", self.slab_axis, self.AXES)


@dataclass(frozen=True)
class Output:
    """``[output]``: where files go (``""``: nowhere; ``--out DIR`` sets it)."""

    dir: str = ""
    fields: bool = True  # write the final fields (fields.npz)
    interval: float = 0.0  # s between HDF5 snapshots (fields/*.h5 + fields.xdmf); 0: none
    checkpoint_every: int = 0  # steps between checkpoints (checkpoints/); 0: none
    all_particles: bool = False  # snapshots hold every particle (removed ones too) and `live`
    check_disk: bool = True  # refuse a run whose files would not fit in the free space

    def __post_init__(self):
        require.non_negative("output", self, "interval", "checkpoint_every")


@dataclass(frozen=True)
class Watchdog:
    """``[watchdog]``: physical bounds of a live particle's temperature, K."""

    min_temperature: float = 0.0
    max_temperature: float = 1.0e5

    def __post_init__(self):
        require.finite("watchdog", self, "min_temperature", "max_temperature")
        if not self.max_temperature > self.min_temperature >= 0.0:
            raise ValueError(
                f"watchdog bounds [{self.min_temperature!r}, {self.max_temperature!r}] K must "
                f"satisfy 0 <= min_temperature < max_temperature"
            )

"""The schema of case ``gaussian_pulse``: the 3D Gaussian heat pulse (seed section 4.1).

The scene has sections ``[lattice]``, ``[numerics]``, ``[time]``, ``[material]`` and
``[parallel]``. Scripts often want one flat set of keys instead:
``GaussianPulse.of(scheme="CSPM", dx=0.5)`` builds a configuration from keys of any
section (the names are unique across them), ``config.with_values(tf=3.0)`` changes some,
and ``config.flat()`` lists them all.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from typing import ClassVar

from psph import require
from psph.config.common import Numerics, Parallel
from psph.config.registry import register
from psph.numerics.lattice import Lattice

ARRANGEMENTS = {"regular": 0.0, "jittered": 0.25}
"""Arrangement -> jitter amplitude in units of dx (the seed's 50% inhomogeneity)."""

BOUNDARY_ROWS = ("PSE", "scheme")


@dataclass(frozen=True)
class PulseLattice:
    """``[lattice]``: the cube ``[-half_width, half_width]^3`` and its particles."""

    dx: float = 0.25
    arrangement: str = "jittered"
    seed: int = 12345  # jitter seed
    half_width: float = 5.0

    def __post_init__(self):
        require.positive("lattice", self, "dx", "half_width")
        require.choice("lattice", "arrangement", self.arrangement, tuple(ARRANGEMENTS))
        if not 0 <= self.seed < 2**63:
            raise ValueError(f"lattice.seed = {self.seed!r} must lie in [0, 2^63)")
        try:
            self.lattice()
        except ValueError as exc:
            raise ValueError(f"lattice.{exc}") from None

    @property
    def jitter(self) -> float:
        return ARRANGEMENTS[self.arrangement]

    def lattice(self) -> Lattice:
        a = self.half_width
        return Lattice((-a, -a, -a), (a, a, a), self.dx, self.jitter, self.seed)


@dataclass(frozen=True)
class PulseNumerics(Numerics):
    """``[numerics]`` of the pulse: the shared keys, RK4 by default, and the scheme of the
    rows next to the fixed outer layer (one-sided supports)."""

    integrator: str = "rk4"
    boundary_rows: str = "PSE"  # rows within 2h of the fixed layer: PSE, or "scheme"
    # each row its scheme's weights: the fixed layer takes energy in and out anyway, so
    # the exact pair coupling conserves nothing here (the benchmark's table stays)
    coupling: str = "rows"

    def __post_init__(self):
        super().__post_init__()
        require.choice("numerics", "boundary_rows", self.boundary_rows, BOUNDARY_ROWS)


@dataclass(frozen=True)
class PulseTime:
    """``[time]``: the run starts from the exact pulse at ``t0`` and ends at ``tf``."""

    t0: float = 0.1
    tf: float = 0.3

    def __post_init__(self):
        require.positive("time", self, "t0", "tf")
        if not self.tf > self.t0:
            raise ValueError(f"time.tf = {self.tf!r} must be after time.t0 = {self.t0!r}")


@dataclass(frozen=True)
class PulseMaterial:
    """``[material]``: the diffusivity (the exact solution is for alpha = 1 units)."""

    alpha: float = 1.0

    def __post_init__(self):
        require.positive("material", self, "alpha")


@register
@dataclass(frozen=True)
class GaussianPulse:
    """A whole ``gaussian_pulse`` scene (defaults: the seed's set-up)."""

    case: ClassVar[str] = "gaussian_pulse"
    shortcuts: ClassVar[dict] = {"dx": "lattice.dx", "arrangement": "lattice.arrangement"}

    lattice: PulseLattice = field(default_factory=PulseLattice)
    numerics: PulseNumerics = field(default_factory=PulseNumerics)
    time: PulseTime = field(default_factory=PulseTime)
    material: PulseMaterial = field(default_factory=PulseMaterial)
    parallel: Parallel = field(default_factory=Parallel)

    @classmethod
    def sections(cls) -> dict:
        """Section name -> its class."""
        return {f.name: f.default_factory().__class__ for f in fields(cls)}

    @classmethod
    def of(cls, **flat) -> "GaussianPulse":
        """A configuration from keys of any section: ``GaussianPulse.of(scheme="CSPM")``."""
        return cls().with_values(**flat)

    def with_values(self, **flat) -> "GaussianPulse":
        """A copy with some keys changed (keys of any section, by their own names)."""
        where = {f.name: section for section, sc in self.sections().items()
                 for f in fields(sc)}
        unknown = [k for k in flat if k not in where]
        if unknown:
            raise TypeError(f"unknown gaussian_pulse keys {unknown}; keys: {', '.join(where)}")
        changes = {}
        for key, value in flat.items():
            changes.setdefault(where[key], {})[key] = value
        return replace(self, **{s: replace(getattr(self, s), **c) for s, c in changes.items()})

    def flat(self) -> dict:
        """Every key of every section, by its own name."""
        return {f.name: getattr(getattr(self, s), f.name) for s, sc in self.sections().items()
                for f in fields(sc)}

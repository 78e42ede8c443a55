"""``[effects.laser]``: the beam's keys, checked (the model: :mod:`psph.physics.effects.laser`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from psph import require
from psph.config.effects.schemas import schema

PROFILES = ("as_printed", "normalised", "uniform")
NORMAL_FACTORS = ("nz", "none")
ABSORBERS = ("exposed", "all_surface")
NORMALS = ("void", "labels")
SAMPLINGS = ("column", "centre")
RESOLVED_RADIUS = 2.0
"""A beam narrower than this many dx is not resolved by the lattice: a warning names the
dx it needs."""


@schema("laser", order=10)
@dataclass(frozen=True)
class LaserParams:
    """``[effects.laser]``: the seed's table-2 beam by default (SI units)."""

    power: float = 100.0  # P_L, W
    absorptivity: float = 0.4  # a_L
    beam_radius: float = 25e-6  # r_b, m
    offset_x: float = 0.0  # beam axis from the centre of the top face (a part's x-y extent), m
    offset_y: float = 0.0
    start: float = 0.0  # pulse on for start <= t < end, s
    end: float = 150e-6
    profile: str = "as_printed"
    normal_factor: str = "nz"
    absorbers: str = "exposed"
    normals: str = "void"
    sampling: str = "column"  # the profile integrated over each column, or at its centre

    def __post_init__(self):
        s = "effects.laser"
        require.non_negative(s, self, "power", "start")
        require.positive(s, self, "beam_radius", "end")
        require.fraction(s, self, "absorptivity")
        require.finite(s, self, "offset_x", "offset_y")
        if not self.end > self.start:
            raise ValueError(
                f"{s}.end = {self.end!r} s must be after {s}.start = {self.start!r} s"
            )
        require.choice(s, "profile", self.profile, PROFILES)
        require.choice(s, "normal_factor", self.normal_factor, NORMAL_FACTORS)
        require.choice(s, "absorbers", self.absorbers, ABSORBERS)
        require.choice(s, "normals", self.normals, NORMALS)
        require.choice(s, "sampling", self.sampling, SAMPLINGS)

    def check_scene(self, config) -> None:
        """The beam must hit the top face and be on before the run ends."""
        d = config.domain
        if d.is_solid:
            self._check_part(d)
        elif not (abs(self.offset_x) <= d.lx / 2 and abs(self.offset_y) <= d.ly / 2):
            raise ValueError(
                f"effects.laser.offset_x, offset_y = ({self.offset_x!r}, {self.offset_y!r}) m "
                f"put the beam axis off the top face; they must lie within +-lx/2 = "
                f"+-{d.lx / 2!r} and +-ly/2 = +-{d.ly / 2!r}"
            )
        if self.start >= config.time.end:
            raise ValueError(
                f"effects.laser.start = {self.start!r} s is not before time.end = "
                f"{config.time.end!r} s: the pulse would never be on"
            )

    def _check_part(self, domain) -> None:
        from psph.geometry import workpiece

        part = workpiece.of(domain, domain.lattice())
        cx, cy = part.centre_xy()
        x, y = cx + self.offset_x, cy + self.offset_y
        if part.column(x, y) < 0:
            lo, hi = part.part.bounds()
            raise ValueError(
                f"effects.laser.offset_x, offset_y = ({self.offset_x!r}, {self.offset_y!r}) m "
                f"put the beam axis at (x, y) = ({x:.4g}, {y:.4g}) m, where it misses the part "
                f"(offsets are from the centre of its x-y extent [{lo[0]:.4g}, {hi[0]:.4g}] x "
                f"[{lo[1]:.4g}, {hi[1]:.4g}] m)")

    @property
    def absorbed_power(self) -> float | None:
        """The power the profile carries over a whole plane (``a_L P_L``, or half of it as
        printed; None for the uniform profile, which has no bound)."""
        if self.profile == "uniform":
            return None
        return self.peak_intensity * math.pi * self.beam_radius**2 / 2.0

    @property
    def peak_intensity(self) -> float:
        """``I(0)`` in W/m^2 for the chosen profile."""
        base = self.absorptivity * self.power / (math.pi * self.beam_radius**2)
        return 2.0 * base if self.profile == "normalised" else base

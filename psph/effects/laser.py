"""The laser: a Gaussian surface flux on the particles the beam reaches (seed eq. 2).

``q_s = n_z a_L P_L / (pi r_b^2) exp(-2 (r / r_b)^2)``, with ``r`` the distance from the
beam axis; the beam points straight down (-z) and its radius is constant.

Which particles absorb, and how much (every choice is a scene option, see
``docs/laser-model.md``):

- ``absorbers = "exposed"`` (default): in each lattice column (x, y) only the topmost
  live particle can be reached, since removed material is transparent and active
  material shadows everything below it; it absorbs if it is a surface particle with
  ``n_z > 0``. ``"all_surface"``: every live surface particle with ``n_z > 0``
  absorbs, shadowed or not.
- The power of an absorber is ``P_i = f(n_z) I(r_i) A_i``, with ``A_i = dx^2`` times
  the part of the column's cross-section inside the box (1/2 at an x or y face) and
  ``I(r) = a_L P_L / (pi r_b^2) exp(-2 r^2 / r_b^2)``.
- ``normals = "void"`` (default): the normal is the gradient of a colour function
  that is 1 in the void (removed particles, and the space above the top face) and 0
  in the material (:func:`psph.labels.void_normals`): it points where the beam comes
  from, also at the bottom of a hole that has thinned to one particle. ``"labels"``:
  the seed's eqs. 22-24 taken literally, with the labels as phases
  (:func:`psph.labels.colour_normals`); it tilts wrongly at a hole's bottom next to
  the bottom wall.
- ``normal_factor = "nz"`` (default, as printed): ``f = n_z`` from the colour-function
  normal. ``"none"``: ``f = 1``; the flux is taken per unit area projected on the beam's
  cross-section, so a tilted wall gets what its column gets.
- ``profile = "as_printed"`` (default): ``I`` as above; it integrates to
  ``a_L P_L / 2`` over a plane. ``"normalised"``: twice that, so that it integrates to
  ``a_L P_L``. ``"uniform"``: the peak ``a_L P_L / (pi r_b^2)`` everywhere (a flat
  flux, for the flat-plate verification case).
- The pulse is on for ``start <= t < end``.

The heating of particle ``i`` is ``dT_i/dt += P_i / (rho c_p V_i)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from psph import checks, labels
from psph.kernels import SUPPORT_FACTOR, kernel_id

PROFILES = ("as_printed", "normalised", "uniform")
NORMAL_FACTORS = ("nz", "none")
ABSORBERS = ("exposed", "all_surface")
NORMALS = ("void", "labels")


@dataclass(frozen=True)
class LaserParams:
    """``[effects.laser]``: the seed's table-2 beam by default (SI units)."""

    power: float = 100.0  # P_L, W
    absorptivity: float = 0.4  # a_L
    beam_radius: float = 25e-6  # r_b, m
    offset_x: float = 0.0  # beam axis relative to the centre of the top face, m
    offset_y: float = 0.0
    start: float = 0.0  # pulse on for start <= t < end, s
    end: float = 150e-6
    profile: str = "as_printed"
    normal_factor: str = "nz"
    absorbers: str = "exposed"
    normals: str = "void"

    def __post_init__(self):
        s = "effects.laser"
        checks.non_negative(s, self, "power", "start")
        checks.positive(s, self, "beam_radius", "end")
        checks.fraction(s, self, "absorptivity")
        checks.finite(s, self, "offset_x", "offset_y")
        if not self.end > self.start:
            raise ValueError(
                f"{s}.end = {self.end!r} s must be after {s}.start = {self.start!r} s"
            )
        checks.choice(s, "profile", self.profile, PROFILES)
        checks.choice(s, "normal_factor", self.normal_factor, NORMAL_FACTORS)
        checks.choice(s, "absorbers", self.absorbers, ABSORBERS)
        checks.choice(s, "normals", self.normals, NORMALS)

    @property
    def peak_intensity(self) -> float:
        """``I(0)`` in W/m^2 for the chosen profile."""
        base = self.absorptivity * self.power / (math.pi * self.beam_radius**2)
        return 2.0 * base if self.profile == "normalised" else base


class Laser:
    """Surface heating by the beam on the absorbing particles."""

    name = "laser"
    kind = "source"
    ledger = "absorbed"
    Params = LaserParams

    def __init__(self, params: LaserParams, sim):
        self.params = params
        self.sim = sim
        lattice = sim.lattice
        self.axis_x = 0.5 * (lattice.lo[0] + lattice.hi[0]) + params.offset_x
        self.axis_y = 0.5 * (lattice.lo[1] + lattice.hi[1]) + params.offset_y
        n = sim.particles.n_owned
        fractions = lattice.boundary_fractions(sim.particles.gid[:n])
        self.column_area = lattice.dx**2 * fractions[:, 0] * fractions[:, 1]
        self.index = np.zeros(0, dtype=np.int64)
        self.rate = np.zeros(0)
        self.power = 0.0
        self.normal_z = np.zeros(0)
        self.grid = labels.LabelGrid(sim.ijk)
        self.offsets = labels.lattice_offsets(sim.operator.h * SUPPORT_FACTOR / lattice.dx)
        self._normal_z = np.full(n, np.nan)
        self.refresh()

    def intensity(self, positions) -> np.ndarray:
        """``I(r)`` in W/m^2 at ``positions`` (seed eq. 2 without ``n_z``)."""
        p = self.params
        if p.profile == "uniform":
            return np.full(positions.shape[0], p.peak_intensity)
        r2 = (positions[:, 0] - self.axis_x) ** 2 + (positions[:, 1] - self.axis_y) ** 2
        return p.peak_intensity * np.exp(-2.0 * r2 / p.beam_radius**2)

    def refresh(self, changed=None):
        """Find the absorbers and their power after the labels changed.

        ``changed`` (bool over owned particles) marks the particles whose support saw a
        label change since the last refresh; only their normals are recomputed (a
        normal depends only on the labels in its support). None recomputes all.
        """
        sim = self.sim
        n = sim.particles.n_owned
        label = sim.label
        if self.params.absorbers == "exposed":
            nx, ny, _ = sim.lattice.counts
            rows = labels.column_tops(sim.ijk, label, n, nx, ny)
            rows = rows[labels.is_surface(label[rows])]
        else:
            rows = np.flatnonzero(labels.is_surface(label[:n]))
        if changed is None:
            self._normal_z = np.full(n, np.nan)
        else:
            self._normal_z[changed] = np.nan
        need = rows[np.isnan(self._normal_z[rows])]
        if need.size:
            self._normal_z[need] = self.normals(need)[:, 2]
        nz = self._normal_z[rows]
        keep = nz > 0.0
        rows, nz = rows[keep], nz[keep]
        factor = nz if self.params.normal_factor == "nz" else np.ones_like(nz)
        power = factor * self.intensity(sim.particles.positions[rows]) * self.column_area[rows]
        self.index = rows
        self.normal_z = nz
        self.rate = power / sim.heat_capacity[rows]
        self.power = float(np.sum(power))

    def normals(self, rows) -> np.ndarray:
        """``(len(rows), 4)``: outward unit normal and ``|grad c|`` of each row."""
        sim = self.sim
        if self.params.normals == "labels":
            return labels.normals(sim.particles, sim.operator, sim.label, rows, sim.kernel)
        out = np.zeros((len(rows), 4))
        labels.void_normals(sim.ijk, np.asarray(rows, dtype=np.int64),
                            self.grid.update(sim.label), self.grid.origin,
                            np.array(sim.lattice.counts, dtype=np.int64), self.offsets,
                            sim.lattice.dx, sim.operator.h, kernel_id(sim.kernel), out)
        return out

    def on(self, t) -> bool:
        return self.params.start <= t < self.params.end

    def add_rate(self, field, t, out) -> float:
        if not self.on(t):
            return 0.0
        out[self.index] += self.rate
        return self.power

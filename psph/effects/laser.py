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
from psph.effects.base import Source, register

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
    offset_x: float = 0.0  # beam axis relative to the centre of the top face (a part's x-y extent), m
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
    def peak_intensity(self) -> float:
        """``I(0)`` in W/m^2 for the chosen profile."""
        base = self.absorptivity * self.power / (math.pi * self.beam_radius**2)
        return 2.0 * base if self.profile == "normalised" else base


@register
class Laser(Source):
    """Surface heating by the beam on the absorbing particles."""

    name = "laser"
    ledger = "absorbed"
    Params = LaserParams
    reads = ("label", "position")
    halo = ("label",)  # the void normals near a rank cut see the neighbour's labels

    @classmethod
    def check_scene(cls, params, config) -> None:
        params.check_scene(config)

    def __init__(self, params: LaserParams, context):
        super().__init__(params, context)
        ctx = context
        lattice = ctx.lattice
        centre = ctx.workpiece.centre_xy()
        self.axis_x = centre[0] + params.offset_x
        self.axis_y = centre[1] + params.offset_y
        n = ctx.n_owned
        gid = ctx.particles.gid[:n]
        self.column_area = ctx.workpiece.column_area(gid)
        # a part's boundary takes its normals from the mesh until removal reaches it
        self.geometric = ctx.workpiece.normals(gid)
        self.touched = np.zeros(n, dtype=np.bool_)
        self.index = np.zeros(0, dtype=np.int64)
        self.rate = np.zeros(0)
        self.power = 0.0
        self.normal_z = np.zeros(0)
        self.void = labels.VoidNormals(lattice, ctx.ijk, ctx.operator.h, ctx.kernel,
                                       ctx.workpiece.exterior_void)
        self._normal_z = np.full(n, np.nan)
        self._tops = self._surface = None  # the absorbers' candidates, made at first use
        self.refresh()

    def state(self) -> dict:
        """A part's particles that removal reached (they take the void's normals)."""
        return {"touched": self.touched} if self.geometric is not None else {}

    def restore(self, state: dict) -> None:
        if "touched" in state:
            self.touched[:] = state["touched"]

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
        ctx = self.context
        n = ctx.n_owned
        label = ctx.label
        some = None if changed is None else np.flatnonzero(changed)
        if self.params.absorbers == "exposed":
            if self._tops is None:
                nx, ny, _ = ctx.lattice.counts
                self._tops = labels.ColumnTops(ctx.ijk, n, nx, ny)
            rows = self._tops.reset(label) if some is None else self._tops.update(label, some)
            rows = rows[labels.is_surface(label[rows])]
        else:
            if self._surface is None:
                self._surface = labels.SurfaceList(n)
            rows = (self._surface.reset(label) if some is None
                    else self._surface.update(label, changed, some))
        if some is None:
            self._normal_z = np.full(n, np.nan)
        else:
            self._normal_z[some] = np.nan
            self.touched[some] = True
        need = rows[np.isnan(self._normal_z[rows])]
        if need.size or some is not None:  # the void's label grid follows every change
            self._normal_z[need] = self.normals(need, some)[:, 2]
        nz = self._normal_z[rows]
        keep = nz > 0.0
        rows, nz = rows[keep], nz[keep]
        factor = nz if self.params.normal_factor == "nz" else np.ones_like(nz)
        power = factor * self.intensity(ctx.particles.positions[rows]) * self.column_area[rows]
        self.index = rows
        self.normal_z = nz
        self.rate = power / ctx.heat_capacity[rows]
        self.power = float(np.sum(power))

    def normals(self, rows, changed=None) -> np.ndarray:
        """``(len(rows), 4)``: outward unit normal and ``|grad c|`` of each row
        (``changed``: the only owned particles whose labels changed since the last call,
        if known)."""
        ctx = self.context
        if self.params.normals == "labels":
            out = labels.normals(ctx.particles, ctx.operator, ctx.label, rows, ctx.kernel)
        else:
            out = self.void(ctx.label, rows, changed, ctx.n_owned)
        if self.geometric is not None:  # a part's own surface: the mesh's normals
            mesh = ~self.touched[rows] & (np.abs(self.geometric[rows]).sum(axis=1) > 0)
            out[mesh, :3] = self.geometric[rows[mesh]]
        return out

    def on(self, t) -> bool:
        return self.params.start <= t < self.params.end

    def max_heating_rate(self, t) -> float:
        dt = self.context.dt
        if not (self.on(t) or self.on(t + 0.5 * dt) or self.on(t + dt)) or not self.rate.size:
            return 0.0
        return float(self.rate.max())

    def add_rate(self, temperature, t, out) -> float:
        if not self.on(t):
            return 0.0
        out[self.index] += self.rate
        return self.power

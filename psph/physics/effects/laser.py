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
- The power of an absorber is ``P_i = f(n_z) I_i A_i``, with ``A_i = dx^2`` times
  the part of the column's cross-section inside the box (1/2 at an x or y face) and
  ``I(r) = a_L P_L / (pi r_b^2) exp(-2 r^2 / r_b^2)``: ``sampling = "column"`` (default)
  takes ``I_i``, the mean of ``I`` over that cross-section (:meth:`Laser.column_mean`),
  so every beam radius deposits the power that falls on an intact face; ``"centre"``
  takes ``I`` at the column's centre (the seed's scenes).
- ``normals = "void"`` (default): the normal is the gradient of a colour function
  that is 1 in the void (removed particles, and the space above the top face) and 0
  in the material (:func:`psph.physics.normals.void_normals`): it points where the beam comes
  from, also at the bottom of a hole that has thinned to one particle. ``"labels"``:
  the seed's eqs. 22-24 taken literally, with the labels as phases
  (:func:`psph.physics.normals.colour_normals`); it tilts wrongly at a hole's bottom next to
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

import numpy as np
from scipy.special import erf, erfc

from psph.log import logger
from psph.physics.absorbers import ColumnTops, SurfaceList
from psph.physics.normals import VoidNormals, colour_normals, normals, void_normals
from psph.geometry import labels
from psph.config.effects.laser import RESOLVED_RADIUS, LaserParams
from psph.physics.effects.base import Source, register


@register
class Laser(Source):
    """Surface heating by the beam on the absorbing particles."""

    name = "laser"
    ledger = "absorbed"
    Params = LaserParams
    reads = ("label", "position")
    halo = ("label",)  # the void normals near a rank cut see the neighbour's labels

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
        self.column_intensity = (self.column_mean(lattice, ctx.ijk[:n])
                                 if params.sampling == "column"
                                 else self.intensity(ctx.particles.positions[:n]))
        if params.beam_radius < RESOLVED_RADIUS * lattice.dx and ctx.comm.is_root:
            logger(ctx.comm).warning(
                f"effects.laser.beam_radius = {params.beam_radius:.3g} m is under "
                f"{RESOLVED_RADIUS:g} dx (dx = {lattice.dx:.3g} m): the lattice does not resolve "
                f"the beam; it needs dx <= {params.beam_radius / RESOLVED_RADIUS:.3g} m")
        # a part's boundary takes its normals from the mesh until removal reaches it
        self.geometric = ctx.workpiece.normals(gid)
        self.touched = np.zeros(n, dtype=np.bool_)
        self.index = np.zeros(0, dtype=np.int64)  # the absorbers
        self.targets = np.zeros(0, dtype=np.int64)  # where their power goes (self.rate)
        self.rate = np.zeros(0)
        self.power = 0.0
        self.normal_z = np.zeros(0)
        self.void = VoidNormals(lattice, ctx.ijk, ctx.operator.h, ctx.kernel,
                                ctx.workpiece.exterior_void,
                                mirrored=ctx.operator.mirror is not None)
        self._normal = np.full((n, 3), np.nan)
        self._tops = self._surface = None  # the absorbers' candidates, made at first use
        self._tree = None  # the local particles' search tree, for the cut faces' spread
        self.cut_shares = None  # psph.numerics.surface_spread.SurfaceSpread of the last refresh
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

    def column_mean(self, lattice, ijk) -> np.ndarray:
        """The mean of ``I`` over each particle's lattice column: the profile integrated
        over the column's cross-section inside the lattice's box (``dx`` wide, centred on
        the node, half at a face), over its area. For the Gaussian the integral is
        separable, ``I(0) prod_axes (r_b/2) sqrt(pi/2) [erf(u_b) - erf(u_a)] / (b - a)`` with
        ``u = sqrt(2) (x - x_axis) / r_b``, so every beam radius deposits on an intact
        face the power that falls on it."""
        p = self.params
        if p.profile == "uniform":
            return np.full(len(ijk), p.peak_intensity)
        mean = np.full(len(ijk), p.peak_intensity)
        s = math.sqrt(2.0) / p.beam_radius
        for axis, centre in ((0, self.axis_x), (1, self.axis_y)):
            node = lattice.lo[axis] + ijk[:, axis] * lattice.dx
            a = np.maximum(node - 0.5 * lattice.dx, lattice.lo[axis])
            b = np.minimum(node + 0.5 * lattice.dx, lattice.hi[axis])
            ua, ub = s * (a - centre), s * (b - centre)
            # erfc on the far side of the axis keeps the tails' digits
            span = np.where(ua >= 0.0, erfc(ua) - erfc(ub),
                            np.where(ub <= 0.0, erfc(-ub) - erfc(-ua), erf(ub) - erf(ua)))
            mean *= 0.5 * math.sqrt(math.pi) * span / (s * (b - a))
        return mean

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
                self._tops = ColumnTops(ctx.ijk, n, nx, ny)
            rows = self._tops.reset(label) if some is None else self._tops.update(label, some)
            rows = rows[labels.is_surface(label[rows])]
        else:
            if self._surface is None:
                self._surface = SurfaceList(n)
            rows = (self._surface.reset(label) if some is None
                    else self._surface.update(label, changed, some))
        if some is None:
            self._normal[:] = np.nan
        else:
            self._normal[some] = np.nan
            self.touched[some] = True
        need = rows[np.isnan(self._normal[rows, 2])]
        if need.size or some is not None:  # the void's label grid follows every change
            self._normal[need] = self.normals(need, some)[:, :3]
        nz = self._normal[rows, 2]
        keep = nz > 0.0
        rows, nz = rows[keep], nz[keep]
        factor = nz if self.params.normal_factor == "nz" else np.ones_like(nz)
        power = factor * self.column_intensity[rows] * self.column_area[rows]
        self.index = rows
        self.normal_z = nz
        self.targets, deposit = self._deposit(rows, power)
        self.rate = deposit / ctx.heat_capacity[self.targets]
        self.power = float(np.sum(deposit))

    def _deposit(self, rows, power):
        """``(targets, W)``: where the absorbers' ``power`` goes. Into the absorbers, or,
        with the top face's flux images (``context.face_spread``), an intact face
        particle's power over the rows under it; with ``context.cut_spread``
        (``numerics.cut_flux = "spread"``) every other absorber's (a cut face, a hole's
        wall and bottom) over the rows nearest to it (:mod:`psph.numerics.surface_spread`).
        Collective then: the shares of an absorber on the next rank are this rank's rows'."""
        ctx = self.context
        if ctx.face_spread is None and not ctx.cut_spread:
            return rows, power
        n = ctx.n_owned
        alive = ctx.label != labels.REMOVED
        total = np.zeros(n)
        alone = np.ones(rows.size, dtype=np.bool_)
        intact = np.zeros(n, dtype=np.bool_)
        if ctx.face_spread is not None:
            intact = ctx.face_spread.intact(alive)
            local = np.zeros(ctx.particles.n_local)
            local[rows] = np.where(intact[rows], power, 0.0)
            ctx.halo.update(local)
            total += ctx.face_spread.deposit(local, n)
            alone &= ~intact[rows]
        if ctx.cut_spread:
            cut = self._cut_spread(rows, intact, alive)
            total += cut.deposit(ctx.comm, np.where(cut.spread[rows], power, 0.0))
            alone &= ~cut.spread[rows]
        total[rows[alone]] += power[alone]
        targets = np.flatnonzero(total != 0.0)
        return targets, total[targets]

    def _cut_spread(self, rows, intact, alive):
        """The spread of the absorbers off the intact face over the rows nearest to them
        (collective): the depth below their tangent planes through the void normals, a half
        spacing out (the lattice's cells end there) or on the box's top face; on a part of
        primitives, the depth below its exact surface."""
        from psph.numerics import surface_spread
        from scipy.spatial import cKDTree

        ctx = self.context
        p = ctx.particles
        if self._tree is None:
            self._tree = cKDTree(p.positions)
        dx = ctx.lattice.dx
        on_top = p.positions[rows, 2] >= ctx.lattice.hi[2] - 1e-9 * dx
        offsets = np.where(on_top, 0.0, 0.5 * dx)
        self.cut_shares = surface_spread.build(
            ctx.operator, ctx.comm, p.positions, p.gid, p.volume, ctx.n_owned, alive, rows,
            self._normal[rows], offsets, self.column_area[rows], taken=intact,
            tree=self._tree, surface=self._foot if ctx.workpiece.solid else None,
            exact=~self.touched[rows])
        return self.cut_shares

    def _foot(self, points) -> tuple:
        """``(depth, outward normal, flux)`` at the foot of each point's perpendicular on the
        nearest face of a part's exact surface that faces the beam
        (:meth:`psph.geometry.solid.Solid.lit_foot`): the beam's flux per true area there
        (W/m^2) is the profile times ``n_z`` (the flux is per projected area), twice with
        ``normal_factor = "nz"``, and 0 where no face is lit."""
        depth, normal = self.context.workpiece.part.lit_foot(points, (0.0, 0.0, 1.0))
        nz = normal[:, 2]
        flux = self.intensity(points + depth[:, None] * normal) * nz
        if self.params.normal_factor == "nz":
            flux *= nz
        return depth, normal, np.where(nz > 0.0, flux, 0.0)

    def normals(self, rows, changed=None) -> np.ndarray:
        """``(len(rows), 4)``: outward unit normal and ``|grad c|`` of each row
        (``changed``: the only owned particles whose labels changed since the last call,
        if known)."""
        ctx = self.context
        if self.params.normals == "labels":
            out = normals(ctx.particles, ctx.operator, ctx.label, rows, ctx.kernel)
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
        out[self.targets] += self.rate
        return self.power
